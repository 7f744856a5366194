#include "motion/retarget.hpp"

#include <algorithm>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "common/atomic_file.hpp"
#include "common/errors.hpp"

namespace chor {

namespace {

std::vector<double> weights_of(const MappedJoint& m, const std::string& map_name) {
  if (m.weights.empty()) return std::vector<double>(m.sources.size(), 1.0 / static_cast<double>(m.sources.size()));
  if (m.weights.size() != m.sources.size())
    throw InputError(map_name, 0, m.target, "needs one weight per source joint");
  return m.weights;
}

// For each target joint, the source joints and weights it blends.
std::vector<Blend> resolve(const Skeleton& source, const std::string& source_name, const Skeleton& target,
                           const JointMap& map) {
  std::vector<Blend> sources(target.size());
  std::vector<bool> mapped(target.size(), false);
  for (const MappedJoint& m : map.targets) {
    const std::string& target_name = m.target;
    const std::vector<std::string>& source_names = m.sources;
    const auto t = target.find(target_name);
    if (!t) throw InputError(map.name, 0, target_name, "is not a joint of the target skeleton");
    if (source_names.empty()) throw InputError(map.name, 0, target_name, "maps to no source joint");
    for (const std::string& s : source_names) {
      const auto j = source.find(s);
      if (!j)
        throw InputError(source_name, 0, s,
                         fmt::format("joint map '{}' needs this joint (for {}), the file's skeleton has none; "
                                     "give --joint-map FILE.json or --skeleton native",
                                     map.name, target_name));
      sources[*t].joints.push_back(*j);
    }
    sources[*t].weights = weights_of(m, map.name);
    mapped[*t] = true;
  }
  for (std::size_t t = 0; t < target.size(); ++t)
    if (!mapped[t]) throw InputError(map.name, 0, target.names[t], "target joint missing from the joint map");
  return sources;
}

// World rest positions from parent-relative offsets (any parent order).
std::vector<Vec3> rest_world_positions(const Skeleton& s) {
  std::vector<Vec3> world(s.size());
  std::vector<bool> done(s.size(), false);
  auto place = [&](auto&& self, std::size_t j) -> const Vec3& {
    if (done[j]) return world[j];
    const int p = s.parents[j];
    world[j] = s.rest_offsets[j];
    if (p >= 0) {
      const Vec3& base = self(self, static_cast<std::size_t>(p));
      for (int k = 0; k < 3; ++k) world[j][k] += base[k];
    }
    done[j] = true;
    return world[j];
  };
  for (std::size_t j = 0; j < s.size(); ++j) place(place, j);
  return world;
}

std::vector<Vec3> retarget_rest_offsets(const Skeleton& source, const Skeleton& target,
                                        const std::vector<Blend>& sources) {
  const std::vector<Vec3> src_world = rest_world_positions(source);
  std::vector<Vec3> world(target.size(), Vec3{0, 0, 0});
  for (std::size_t t = 0; t < target.size(); ++t) {
    for (std::size_t i = 0; i < sources[t].joints.size(); ++i)
      for (int k = 0; k < 3; ++k) world[t][k] += src_world[sources[t].joints[i]][k] * sources[t].weights[i];
  }
  std::vector<Vec3> offsets(target.size());
  for (std::size_t t = 0; t < target.size(); ++t) {
    offsets[t] = world[t];
    if (const int p = target.parents[t]; p >= 0)
      for (int k = 0; k < 3; ++k) offsets[t][k] -= world[p][k];
  }
  return offsets;
}

}  // namespace

JointMap parse_joint_map(const std::string& json_text, const std::string& name) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(json_text);
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(name, 0, "", fmt::format("not valid JSON: {}", e.what()));
  }
  if (!j.is_object()) throw InputError(name, 0, "", "a joint map must be a JSON object {\"Target\": \"source\", ...}");
  JointMap map{name, {}};
  for (const auto& [target, value] : j.items()) {
    std::vector<std::string> sources;
    if (value.is_string()) {
      sources.push_back(value.get<std::string>());
    } else if (value.is_array()) {
      for (const auto& s : value) {
        if (!s.is_string()) throw InputError(name, 0, target, "source joints must be strings");
        sources.push_back(s.get<std::string>());
      }
    } else {
      throw InputError(name, 0, target, "must be a joint name or a list of joint names");
    }
    map.targets.push_back({target, std::move(sources), {}, "from the map file"});
  }
  return map;
}

JointMap load_joint_map(const std::filesystem::path& path) {
  return parse_joint_map(read_file(path), path.string());
}

FrameRetarget::FrameRetarget(const Skeleton& source, const std::string& source_name, const Skeleton& target,
                             const JointMap& map)
    : blends_(resolve(source, source_name, target, map)), source_joints_(source.size()) {}

void FrameRetarget::apply(const float* in, float* out) const {
  for (std::size_t t = 0; t < blends_.size(); ++t) {
    const Blend& b = blends_[t];
    for (int k = 0; k < 3; ++k) {
      double sum = 0;
      for (std::size_t i = 0; i < b.joints.size(); ++i) sum += in[b.joints[i] * 3 + k] * b.weights[i];
      out[t * 3 + k] = static_cast<float>(sum);
    }
  }
}

Clip retarget(const Clip& source, const Skeleton& target, const JointMap& map) {
  const auto sources = resolve(source.skeleton, source.source.path.empty() ? source.name : source.source.path, target, map);
  Clip out;
  out.name = source.name;
  out.fps = source.fps;
  out.source = source.source;
  out.skeleton = target;
  if (!source.skeleton.rest_offsets.empty())
    out.skeleton.rest_offsets = retarget_rest_offsets(source.skeleton, target, sources);
  const std::size_t frames = source.frames(), tj = target.size(), sj = source.joints();
  out.positions.assign(frames * tj * 3, 0.f);
  if (!source.confidence.empty()) out.confidence.assign(frames * tj, static_cast<std::uint8_t>(Tracking::Tracked));
  for (std::size_t f = 0; f < frames; ++f) {
    const float* in = source.frame(f);
    float* o = out.frame(f);
    for (std::size_t t = 0; t < tj; ++t) {
      const Blend& b = sources[t];
      for (int k = 0; k < 3; ++k) {
        double sum = 0;
        for (std::size_t i = 0; i < b.joints.size(); ++i) sum += in[b.joints[i] * 3 + k] * b.weights[i];
        o[t * 3 + k] = static_cast<float>(sum);
      }
      if (!out.confidence.empty())
        for (std::size_t j : b.joints)
          out.confidence[f * tj + t] = std::min(out.confidence[f * tj + t], source.confidence[f * sj + j]);
    }
  }
  return out;
}

}  // namespace chor
