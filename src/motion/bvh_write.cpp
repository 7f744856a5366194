// Writing BVH: joint rotations solved from positions (the inverse of
// bvh_to_clip's forward kinematics).
#include <cctype>
#include <cmath>
#include <iterator>
#include <numbers>

#include <fmt/format.h>

#include "common/atomic_file.hpp"
#include "common/errors.hpp"
#include "motion/bvh.hpp"
#include "motion/pose.hpp"
#include "motion/rotation.hpp"

namespace chor {

namespace {

constexpr double kDegreesPerRadian = 180.0 / std::numbers::pi;
// Rotation orders as axis indices (0 X, 1 Y, 2 Z): CMU's root and joints.
constexpr std::array<int, 3> kRootOrder = {2, 1, 0};
constexpr std::array<int, 3> kJointOrder = {2, 0, 1};
// A bone or a direction shorter than this (metres) points nowhere.
constexpr double kMinLength = 1e-6;

Vec3 times(const Vec3& a, double s) { return {a[0] * s, a[1] * s, a[2] * s}; }
double length(const Vec3& a) { return std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]); }

// BVH names are single words: whitespace would split them.
std::string bvh_name(const std::string& name) {
  std::string out = name.empty() ? "joint" : name;
  for (char& c : out)
    if (std::isspace(static_cast<unsigned char>(c))) c = '_';
  return out;
}

bool is_end_site(const Skeleton& s, const std::vector<std::vector<int>>& children, int j) {
  const int p = s.parents[j];
  return p >= 0 && children[j].empty() && s.names[j] == s.names[p] + "_End";
}

std::vector<BvhChannel> channels_for(bool root) {
  using C = BvhChannel;
  if (root) return {C::Xposition, C::Yposition, C::Zposition, C::Zrotation, C::Yrotation, C::Xrotation};
  return {C::Zrotation, C::Xrotation, C::Yrotation};
}

// The hierarchy: one BVH joint per skeleton joint in depth-first order, and
// an End Site after every leaf that is not one already. `bvh_index` receives
// each skeleton joint's place in bvh.joints.
void build_hierarchy(const Clip& clip, const PoseSolver& solver, double units_per_metre, BvhFile& bvh,
                     std::vector<int>& bvh_index) {
  const Skeleton& s = clip.skeleton;
  bvh_index.assign(s.size(), -1);
  for (int j : solver.order()) {
    const int p = s.parents[j];
    BvhJoint joint;
    joint.name = bvh_name(s.names[j]);
    joint.parent = p < 0 ? -1 : bvh_index[p];
    // The root's rest position is 0: its position channels say where it is.
    if (p >= 0) joint.offset = times(solver.rest()[j], units_per_metre);
    joint.end_site = is_end_site(s, solver.children(), j);
    if (!joint.end_site) {
      joint.channels = channels_for(p < 0);
      joint.first_channel = bvh.channel_count;
      bvh.channel_count += joint.channels.size();
    }
    bvh_index[j] = static_cast<int>(bvh.joints.size());
    bvh.joints.push_back(joint);
    if (solver.children()[j].empty() && !joint.end_site) {
      // Tools draw a leaf's bone to its End Site: half its own bone further on.
      BvhJoint end;
      end.name = joint.name + "_End";
      end.parent = bvh_index[j];
      end.end_site = true;
      end.offset = length(joint.offset) > kMinLength * units_per_metre ? times(joint.offset, 0.5)
                                                                        : Vec3{0, 0.05 * units_per_metre, 0};
      bvh.joints.push_back(end);
    }
  }
}

}  // namespace

BvhFile clip_to_bvh(const Clip& clip, const BvhWriteOptions& options) {
  clip.validate();
  if (clip.skeleton.dancers() != 1)
    throw ParameterError(fmt::format("clip {} holds a couple: a BVH file here is one dancer's body; write each dancer "
                                     "on its own (motion/couple_clip.hpp: dancer_of)",
                                     clip.name));
  if (!(options.metres_per_unit > 0)) throw ParameterError("BVH units: metres per unit must be positive");
  if (!(clip.fps > 0)) throw ParameterError(fmt::format("clip {}: fps must be positive to write BVH", clip.name));
  const double units_per_metre = 1 / options.metres_per_unit;
  PoseSolver solver(clip.skeleton, rest_offsets_at_clip_lengths(clip));
  BvhFile bvh;
  std::vector<int> bvh_index;
  build_hierarchy(clip, solver, units_per_metre, bvh, bvh_index);
  bvh.frame_time = 1 / clip.fps;
  bvh.frames = clip.frames();
  bvh.motion.assign(bvh.frames * bvh.channel_count, 0.0);
  std::vector<std::array<double, 3>> previous(clip.joints(), {0, 0, 0});
  for (std::size_t t = 0; t < bvh.frames; ++t) {
    solver.solve(clip.frame(t));
    double* values = bvh.motion.data() + t * bvh.channel_count;
    for (int j : solver.order()) {
      const BvhJoint& joint = bvh.joints[bvh_index[j]];
      if (joint.end_site) continue;
      double* v = values + joint.first_channel;
      const bool root = joint.parent < 0;
      if (root) {
        for (int k = 0; k < 3; ++k) v[k] = solver.solved_position(j)[k] * units_per_metre;
        v += 3;
      }
      previous[j] = nearest_euler(euler_angles(solver.local_rotation(j), root ? kRootOrder : kJointOrder), previous[j]);
      for (int k = 0; k < 3; ++k) v[k] = previous[j][k] * kDegreesPerRadian;
    }
  }
  return bvh;
}

std::string format_bvh(const BvhFile& bvh) {
  static constexpr std::array<const char*, 6> kNames = {"Xposition", "Yposition", "Zposition",
                                                        "Xrotation", "Yrotation", "Zrotation"};
  std::string out = "HIERARCHY\n";
  auto line = std::back_inserter(out);
  std::vector<int> open;  // joints whose '}' is still to come
  auto indent = [&] { return std::string(2 * open.size(), ' '); };
  auto close_until = [&](int parent) {
    while (!open.empty() && open.back() != parent) {
      open.pop_back();
      fmt::format_to(line, "{}}}\n", indent());
    }
  };
  for (std::size_t i = 0; i < bvh.joints.size(); ++i) {
    const BvhJoint& j = bvh.joints[i];
    close_until(j.parent);
    if (j.end_site) fmt::format_to(line, "{}End Site\n", indent());
    else fmt::format_to(line, "{}{} {}\n", indent(), j.parent < 0 ? "ROOT" : "JOINT", j.name);
    fmt::format_to(line, "{}{{\n", indent());
    open.push_back(static_cast<int>(i));
    fmt::format_to(line, "{}OFFSET {:.6f} {:.6f} {:.6f}\n", indent(), j.offset[0], j.offset[1], j.offset[2]);
    if (!j.end_site) {
      fmt::format_to(line, "{}CHANNELS {}", indent(), j.channels.size());
      for (BvhChannel c : j.channels) fmt::format_to(line, " {}", kNames[static_cast<int>(c)]);
      out += '\n';
    }
  }
  close_until(-1);
  fmt::format_to(line, "MOTION\nFrames: {}\nFrame Time: {}\n", bvh.frames, bvh.frame_time);
  for (std::size_t t = 0; t < bvh.frames; ++t) {
    const double* v = bvh.motion.data() + t * bvh.channel_count;
    for (std::size_t k = 0; k < bvh.channel_count; ++k) fmt::format_to(line, "{}{:.6f}", k ? " " : "", v[k]);
    out += '\n';
  }
  return out;
}

void write_bvh(const Clip& clip, const std::filesystem::path& path, const BvhWriteOptions& options) {
  write_file_atomic(path, format_bvh(clip_to_bvh(clip, options)));
}

}  // namespace chor
