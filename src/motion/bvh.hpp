// BVH (Biovision Hierarchy): a joint tree with rest offsets, then one line of
// channel values (positions, Euler angles in degrees) per frame. Parsing keeps
// the file's own description; forward kinematics turns it into a Clip.
#pragma once
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "motion/clip.hpp"

namespace chor {

enum class BvhChannel : std::uint8_t { Xposition, Yposition, Zposition, Xrotation, Yrotation, Zrotation };

struct BvhJoint {
  std::string name;  // End Sites are named after their parent: "<parent>_End"
  int parent = -1;
  Vec3 offset{0, 0, 0};  // file units
  std::vector<BvhChannel> channels;  // in the file's order; empty for End Sites
  bool end_site = false;
  std::size_t first_channel = 0;  // index of this joint's first value in a frame line
};

struct BvhFile {
  std::vector<BvhJoint> joints;  // depth-first order: parents before children
  std::size_t channel_count = 0;  // values per frame line
  double frame_time = 0;          // seconds, as the header says
  std::size_t frames = 0;
  std::vector<double> motion;  // frames x channel_count
};

struct BvhOptions {
  double metres_per_unit = 0.01;  // the CMU files are in centimetres
  double fps_override = 0;        // > 0 replaces 1 / Frame Time (the salsa files' header is wrong)
};

// `name` is used in errors ("NAME:LINE: field: ...").
BvhFile parse_bvh(const std::string& text, const std::string& name);

// World positions by forward kinematics, in metres, every joint and End Site.
// The skeleton's rest offsets are the file's OFFSETs scaled to metres.
Clip bvh_to_clip(const BvhFile& bvh, const BvhOptions& options, const std::string& name);

Clip read_bvh(const std::filesystem::path& path, const BvhOptions& options = {});

// Writing: the inverse of bvh_to_clip. Each joint's rotation is solved from
// the positions so that its bones point where the clip's joints are (a joint
// with several children: the best fit of all of them) on the skeleton's rest
// shape (its rest offsets, or without them, Kinect's, the first frame's
// bones) at the clip's median bone lengths: one body for the file, the
// clip's own, so that a clip on a rigid body (chor generate's, --rigid) is
// written as its positions are, and a frame that stretches is put back on
// it. The root's position channels carry the clip's root. Channels are
// CMU's: the root "Xposition Yposition Zposition Zrotation Yrotation
// Xrotation", every other joint "Zrotation Xrotation Yrotation". Leaves named
// "<parent>_End" become End Sites; other leaves get an End Site of their own.
struct BvhWriteOptions {
  double metres_per_unit = 0.01;  // centimetres, as the CMU files
};
BvhFile clip_to_bvh(const Clip& clip, const BvhWriteOptions& options = {});
std::string format_bvh(const BvhFile& bvh);
// Written atomically.
void write_bvh(const Clip& clip, const std::filesystem::path& path, const BvhWriteOptions& options = {});

// Length units a user may name: "m", "cm", "mm", "in", "ft" -> metres per unit.
double metres_per_unit(const std::string& unit);

}  // namespace chor
