// BVH files as other exporters write them (issue 29), for the floor and
// Blender tests: a Mixamo-named body (hips, three spine joints, neck, head,
// arms, legs with feet and toes) in centimetres, its legs swinging in turn,
// its toes 2 cm above y = 0 at rest when the hips are 87 cm up. Exporters put that
// height in different places: Mixamo in the root's OFFSET and in its
// position channels (OFFSET 0 99.79 0, channels 87), Reallusion in the OFFSET
// alone (channels 0), so what the channels and the OFFSET hold is the
// caller's.
#pragma once
#include <cmath>
#include <numbers>
#include <string>

#include <fmt/format.h>

namespace chor::test {

constexpr double kExporterHipHeightCm = 87;

struct ExporterBvh {
  double root_offset_y = 99.79;   // cm, the root's OFFSET
  double channel_y = 87;          // cm, its Yposition channel (plus a 2 cm bob)
  double root_offset_x = 3, root_offset_z = -4;  // a Mixamo root OFFSET is rarely on the axis
  int frames = 90;
  double fps = 30;
  // A joint that carries Yposition alone (Blender takes X and Z as 0 then), for the Blender comparison.
  bool partial_position_channels = false;
};

inline std::string exporter_bvh(const ExporterBvh& e) {
  std::string h = "HIERARCHY\n";
  int depth = 0;
  auto line = [&](const std::string& s) { h += std::string(2 * depth, ' ') + s + "\n"; };
  auto open = [&](const std::string& kind, const std::string& name, double x, double y, double z,
                  const std::string& channels) {
    line(kind + " " + name);
    line("{");
    ++depth;
    line(fmt::format("OFFSET {:.2f} {:.2f} {:.2f}", x, y, z));
    if (!channels.empty()) line(channels);
  };
  auto close = [&] {
    --depth;
    line("}");
  };
  auto end_site = [&](double x, double y, double z) {
    open("End", "Site", x, y, z, "");
    close();
  };
  const std::string rot = "CHANNELS 3 Zrotation Xrotation Yrotation";
  open("ROOT", "mixamorig:Hips", e.root_offset_x, e.root_offset_y, e.root_offset_z,
       "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation");
  open("JOINT", "mixamorig:Spine", 0, 10, 0, e.partial_position_channels ? "CHANNELS 4 Yposition Zrotation Xrotation Yrotation" : rot);
  open("JOINT", "mixamorig:Spine1", 0, 12, 0, rot);
  open("JOINT", "mixamorig:Spine2", 0, 12, 0, rot);
  open("JOINT", "mixamorig:Neck", 0, 15, 0, rot);
  open("JOINT", "mixamorig:Head", 0, 10, 0, rot);
  end_site(0, 18, 0);
  close();
  close();
  for (int side : {1, -1}) {
    const std::string s = side > 0 ? "Left" : "Right";
    open("JOINT", "mixamorig:" + s + "Shoulder", 6 * side, 12, 0, rot);
    open("JOINT", "mixamorig:" + s + "Arm", 12 * side, 0, 0, rot);
    open("JOINT", "mixamorig:" + s + "ForeArm", 26 * side, 0, 0, rot);
    open("JOINT", "mixamorig:" + s + "Hand", 24 * side, 0, 0, rot);
    end_site(10 * side, 0, 0);
    close();
    close();
    close();
    close();
  }
  close();  // Spine2
  close();  // Spine1
  close();  // Spine
  for (int side : {1, -1}) {
    const std::string s = side > 0 ? "Left" : "Right";
    open("JOINT", "mixamorig:" + s + "UpLeg", 9 * side, -6, 0, rot);
    open("JOINT", "mixamorig:" + s + "Leg", 0, -40, 0, rot);
    open("JOINT", "mixamorig:" + s + "Foot", 0, -36, 0, rot);
    open("JOINT", "mixamorig:" + s + "ToeBase", 0, -3, 10, rot);
    end_site(0, 0, 7);
    close();
    close();
    close();
    close();
  }
  close();  // Hips
  h += fmt::format("MOTION\nFrames: {}\nFrame Time: {:.8f}\n", e.frames, 1 / e.fps);
  // Channels in the order above: hips (6), spine (3 or 4), spine1, spine2,
  // neck, head, each arm's 4 joints, each leg's 4 (3 values each).
  for (int t = 0; t < e.frames; ++t) {
    const double phase = 2 * std::numbers::pi * t / 30;
    const double swing = 25 * std::sin(phase);  // degrees: one leg forward, the other back
    std::string f = fmt::format("{:.4f} {:.4f} {:.4f} {:.4f} 0 {:.4f}", 0.5 * t, e.channel_y + 2 * std::sin(2 * phase),
                                -0.3 * t, 3 * std::sin(phase), 10 * std::sin(phase / 2));
    f += e.partial_position_channels ? fmt::format(" {:.4f} 0 {:.4f} 0", 10 + std::sin(phase), 5 * std::sin(phase))
                                     : fmt::format(" 0 {:.4f} 0", 5 * std::sin(phase));
    for (int k = 0; k < 4; ++k) f += fmt::format(" 0 {:.4f} 0", 2 * std::sin(phase + k));
    for (int side : {1, -1})
      f += fmt::format(" {:.4f} 0 0 0 0 {:.4f} 0 {:.4f} 0 0 0 0", -70.0 * side, 20 * std::sin(phase) * side,
                       10 * std::cos(phase));
    for (int side : {1, -1}) {
      const double hip = side * swing;
      // The back leg's knee bends, so that only the toes of a swinging foot stay near the floor.
      f += fmt::format(" 0 {:.4f} 0 0 {:.4f} 0 0 {:.4f} 0 0 0 0", hip, std::max(0.0, -hip) * 1.2, -std::max(0.0, -hip) * 0.3);
    }
    h += f + "\n";
  }
  return h;
}

}  // namespace chor::test
