// Rigs for the automatic joint-map tests: one human-shaped body written as a
// small BVH under any rig's names (only the names and which joints exist
// differ), read back, and put on Kinect25, so that each Kinect joint can be
// checked against the source joint it should sit on.
#pragma once
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <map>
#include <string>
#include <tuple>
#include <vector>

#include "motion/bvh.hpp"
#include "motion/import.hpp"
#include "motion/joint_conventions.hpp"
#include "test_util.hpp"

namespace chor::rig_test {

// The shared body: key, parent key, offset from the parent (cm; Y up, the
// figure's left is +X, its toes point +Z).
struct RigPart {
  std::string key, parent;
  double x, y, z;
};

// Parts a rig may leave out without moving the others: "floor" (a root on the
// ground below the hips), "pelvis" (the legs' joint below the hips), twist
// bones on the chain ("shldr_twist", "forearm_twist_in") and beside it
// ("upperarm_twist", "forearm_twist", "thigh_twist", "calf_twist"), a second
// neck joint, the jaw, and a game rig's IK targets.
inline std::vector<RigPart> body() {
  std::vector<RigPart> parts = {{"floor", "", 0, 0, 0},          {"hips", "floor", 0, 95, 0},
                                 {"pelvis", "hips", 0, -2, 0},    {"ik_foot_root", "floor", 0, 0, 0},
                                 {"spine", "hips", 0, 10, 0},     {"spine2", "spine", 0, 8, 0},
                                 {"chest", "spine2", 0, 8, 0},    {"neck", "chest", 0, 20, 0},
                                 {"neck2", "neck", 0, 5, 0},      {"head", "neck2", 0, 5, 0},
                                 {"jaw", "head", 0, -4, 6},       {"head_top", "head", 0, 18, 0}};
  for (const auto& sided : {std::pair<std::string, double>{"l", 1.0}, {"r", -1.0}}) {
    const std::string side = sided.first;
    const double sign = sided.second;
    auto k = [&](const char* name) { return std::string(name) + "_" + side; };
    const std::vector<RigPart> limbs = {{k("clavicle"), "chest", sign * 3, 17, 0},
                                         {k("upperarm"), k("clavicle"), sign * 14, 0, 0},
                                         {k("upperarm_twist"), k("upperarm"), sign * 14, 0, 0},
                                         {k("shldr_twist"), k("upperarm"), sign * 10, 0, 0},
                                         {k("forearm"), k("shldr_twist"), sign * 18, 0, 0},
                                         {k("forearm_twist"), k("forearm"), sign * 13, 0, 0},
                                         {k("forearm_twist_in"), k("forearm"), sign * 9, 0, 0},
                                         {k("hand"), k("forearm_twist_in"), sign * 17, 0, 0},
                                         {k("middle1"), k("hand"), sign * 9, 0, 0},
                                         {k("middle_tip"), k("middle1"), sign * 9, 0, 0},
                                         {k("thumb_tip"), k("hand"), sign * 5, 0, 5},
                                         {k("thigh"), "pelvis", sign * 9, -3, 0},
                                         {k("thigh_twist"), k("thigh"), 0, -21, 0},
                                         {k("shin"), k("thigh"), 0, -42, 0},
                                         {k("calf_twist"), k("shin"), 0, -20, 0},
                                         {k("foot"), k("shin"), 0, -41, 0},
                                         {k("toe"), k("foot"), 0, -5, 12},
                                         {k("toe_tip"), k("toe"), 0, 0, 5},
                                         {k("ik_foot"), "ik_foot_root", sign * 9, 7, 0}};
    parts.insert(parts.end(), limbs.begin(), limbs.end());
  }
  return parts;
}

// A rig's names for the body's parts: "KEY" -> name; a name ending in "!" is
// written as an End Site (the reader names it PARENT_End); a part left out
// hangs its children on its nearest ancestor.
using Rig = std::map<std::string, std::string>;

struct BvhWriter {
  explicit BvhWriter(const Rig& r, bool six = false) : rig(r), six_channels(six) {}
  const Rig& rig;
  std::vector<RigPart> parts = body();  // a test may add parts (helper bones)
  bool six_channels;
  std::string text;
  int channels = 0;

  // Children of `key` in the written tree, with their offsets from it.
  void children(const std::string& key, double ox, double oy, double oz,
                std::vector<std::tuple<std::string, double, double, double>>& out) const {
    for (const RigPart& p : parts)
      if (key == p.parent) {
        if (rig.count(p.key))
          out.emplace_back(p.key, ox + p.x, oy + p.y, oz + p.z);
        else
          children(p.key, ox + p.x, oy + p.y, oz + p.z, out);
      }
  }
  void joint(const std::string& key, double x, double y, double z, int depth, bool root) {
    const std::string pad(depth * 2, ' '), name = rig.at(key);
    if (name.ends_with("!")) {
      text += fmt::format("{}End Site\n{}{{\n{}  OFFSET {} {} {}\n{}}}\n", pad, pad, pad, x, y, z, pad);
      return;
    }
    const bool six = root || six_channels;
    text += fmt::format(
        "{}{} {}\n{}{{\n{}  OFFSET {} {} {}\n{}  CHANNELS {} "
        "{}Zrotation Xrotation Yrotation\n",
        pad, root ? "ROOT" : "JOINT", name, pad, pad, x, y, z, pad, six ? 6 : 3,
        six ? "Xposition Yposition Zposition " : "");
    channels += six ? 6 : 3;
    std::vector<std::tuple<std::string, double, double, double>> kids;
    children(key, 0, 0, 0, kids);
    for (const auto& [k, kx, ky, kz] : kids) joint(k, kx, ky, kz, depth + 1, false);
    text += pad + "}\n";
  }
  // The rest pose, then frames with the root moved and every joint turned.
  std::string write(int frames = 2) {
    if (rig.count("floor"))
      joint("floor", 0, 0, 0, 0, true);
    else
      joint("hips", 0, 95, 0, 0, true);
    std::string motion = fmt::format("MOTION\nFrames: {}\nFrame Time: 0.0333333\n", frames);
    for (int f = 0; f < frames; ++f) {
      for (int c = 0; c < channels; ++c) motion += fmt::format("{} ", f == 0 ? 0.0 : 3.0 + (c * 7 + f) % 11);
      motion += "\n";
    }
    return "HIERARCHY\n" + text + motion;
  }
};

struct Imported {
  Clip source, kinect;
  MapChoice map;
};

inline Imported import_rig(const test::TempDir& dir, const Rig& rig, bool six_channels = false) {
  BvhWriter w(rig, six_channels);
  const auto file = dir.file("rig.bvh", w.write());
  Imported out;
  out.source = read_bvh(file);
  ImportOptions keep_rate;
  keep_rate.fps = 0;
  keep_rate.keep_height = true;  // the map's joints against read_bvh's, not stood on the floor
  out.kinect = import_clip(file, keep_rate, &out.map);
  return out;
}

// Kinect joint `target` lies at the mean of the source joints, in every frame.
inline void expect_on(const Imported& im, const std::string& target, const std::vector<std::string>& sources) {
  const auto t = im.kinect.skeleton.find(target);
  ASSERT_TRUE(t) << target;
  for (std::size_t f = 0; f < im.kinect.frames(); ++f)
    for (int k = 0; k < 3; ++k) {
      double mean = 0;
      for (const std::string& s : sources) {
        const auto j = im.source.skeleton.find(s);
        ASSERT_TRUE(j) << s;
        mean += im.source.frame(f)[*j * 3 + k] / static_cast<double>(sources.size());
      }
      EXPECT_NEAR(im.kinect.frame(f)[*t * 3 + k], mean, 1e-5) << target << " on " << sources[0] << ", frame " << f;
    }
}

inline void expect_synthesised(const Imported& im, const std::vector<std::string>& joints) {
  EXPECT_EQ(im.map.synthesised, joints) << describe(im.map);
}

// Every rig below names these parts; each test adds the rest.
inline Rig with_sides(Rig rig, const std::map<std::string, std::string>& sided, const std::string& left,
                      const std::string& right) {
  for (const auto& [key, pattern] : sided)
    for (const auto& [side, spelling] : {std::pair{"l", left}, std::pair{"r", right}}) {
      std::string name = pattern;
      name.replace(name.find('*'), 1, spelling);
      rig[key + "_" + side] = name;
    }
  return rig;
}

}  // namespace chor::rig_test
