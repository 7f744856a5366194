#include "motion/retarget.hpp"

#include <algorithm>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "common/atomic_file.hpp"
#include "common/errors.hpp"

namespace chor {

namespace {

// For each target joint, the indices of its source joints.
std::vector<std::vector<std::size_t>> resolve(const Clip& source, const Skeleton& target, const JointMap& map) {
  std::vector<std::vector<std::size_t>> sources(target.size());
  std::vector<bool> mapped(target.size(), false);
  for (const auto& [target_name, source_names] : map.targets) {
    const auto t = target.find(target_name);
    if (!t) throw InputError(map.name, 0, target_name, "is not a joint of the target skeleton");
    if (source_names.empty()) throw InputError(map.name, 0, target_name, "maps to no source joint");
    for (const std::string& s : source_names) {
      const auto j = source.skeleton.find(s);
      if (!j)
        throw InputError(source.source.path.empty() ? source.name : source.source.path, 0, s,
                         fmt::format("joint map '{}' needs this joint (for {}), the file's skeleton has none; "
                                     "give --joint-map FILE.json or --skeleton native",
                                     map.name, target_name));
      sources[*t].push_back(*j);
    }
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
                                        const std::vector<std::vector<std::size_t>>& sources) {
  const std::vector<Vec3> src_world = rest_world_positions(source);
  std::vector<Vec3> world(target.size(), Vec3{0, 0, 0});
  for (std::size_t t = 0; t < target.size(); ++t) {
    for (std::size_t j : sources[t])
      for (int k = 0; k < 3; ++k) world[t][k] += src_world[j][k] / static_cast<double>(sources[t].size());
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

const JointMap& cmu_to_kinect25_map() {
  // Kinect places its joints at the body's landmarks; the CMU joints nearest to
  // each. Head: Kinect's is the head's centre, near the eyes' midpoint;
  // SpineShoulder: between the collar bones; HandLeft: the palm, at the
  // middle finger's base; FootLeft: the toes (the foot's End Site).
  static const JointMap map{
      "cmu",
      {{"SpineBase", {"hip"}},
       {"SpineMid", {"abdomen"}},
       {"Neck", {"neck"}},
       {"Head", {"leftEye", "rightEye"}},
       {"ShoulderLeft", {"lShldr"}},
       {"ElbowLeft", {"lForeArm"}},
       {"WristLeft", {"lHand"}},
       {"HandLeft", {"lMid1"}},
       {"ShoulderRight", {"rShldr"}},
       {"ElbowRight", {"rForeArm"}},
       {"WristRight", {"rHand"}},
       {"HandRight", {"rMid1"}},
       {"HipLeft", {"lThigh"}},
       {"KneeLeft", {"lShin"}},
       {"AnkleLeft", {"lFoot"}},
       {"FootLeft", {"lFoot_End"}},
       {"HipRight", {"rThigh"}},
       {"KneeRight", {"rShin"}},
       {"AnkleRight", {"rFoot"}},
       {"FootRight", {"rFoot_End"}},
       {"SpineShoulder", {"lCollar", "rCollar"}},
       {"HandTipLeft", {"lMid2_End"}},
       {"ThumbLeft", {"lThumb2_End"}},
       {"HandTipRight", {"rMid2_End"}},
       {"ThumbRight", {"rThumb2_End"}}}};
  return map;
}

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
    map.targets.emplace_back(target, std::move(sources));
  }
  return map;
}

JointMap load_joint_map(const std::filesystem::path& path) {
  return parse_joint_map(read_file(path), path.string());
}

Clip retarget(const Clip& source, const Skeleton& target, const JointMap& map) {
  const auto sources = resolve(source, target, map);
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
      const double w = 1.0 / static_cast<double>(sources[t].size());
      for (int k = 0; k < 3; ++k) {
        double sum = 0;
        for (std::size_t j : sources[t]) sum += in[j * 3 + k];
        o[t * 3 + k] = static_cast<float>(sum * w);
      }
      if (!out.confidence.empty())
        for (std::size_t j : sources[t])
          out.confidence[f * tj + t] = std::min(out.confidence[f * tj + t], source.confidence[f * sj + j]);
    }
  }
  return out;
}

}  // namespace chor
