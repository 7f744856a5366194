// Drawing one frame of a scene (one or more figures, each a clip with a colour
// per frame) onto a cairo context: the floor grid, trails, bones, joints, the
// head, the clock and a legend.
#pragma once
#include <string>
#include <vector>

#include <cairo.h>

#include "motion/clip.hpp"
#include "render/camera.hpp"
#include "render/plot.hpp"  // Color, palette (a file takes one colour, a session two), LegendEntry

namespace chor::render {

struct StickFigure {
  Clip clip;
  std::vector<Color> colours;       // one per frame of the clip
  std::vector<int> trail_joints;  // joints whose recent path is drawn
  // Past its last frame a figure holds its last pose (drawn faded).
  std::size_t frame_at(std::size_t t) const { return std::min(t, clip.frames() - 1); }
};

// All the figures of a render, on one clock.
struct Scene {
  std::vector<StickFigure> figures;
  std::vector<LegendEntry> legend;
  double fps = 30;
  std::size_t frames() const;  // the longest figure's
  std::vector<const Clip*> clips() const;
};

// The floor: a grid on the plane y = the lowest foot height of the scene,
// under the motion's footprint and a little beyond it.
struct Floor {
  double y = 0, x0 = 0, x1 = 0, z0 = 0, z1 = 0, step = 0.5;
};
Floor floor_under(const Scene& scene);

struct Style {
  Color background{0.97, 0.97, 0.95}, grid{0.80, 0.80, 0.78};
  std::size_t trail_frames = 0;  // 0: no trails
  bool clock = true, legend = true;
  // Sizes in pixels scale with the image: a 640-pixel-wide frame has 3.5-pixel joints.
  double joint_radius(int width) const { return std::max(2.0, width / 180.0); }
  double bone_width(int width) const { return std::max(1.5, width / 260.0); }
};

// Draws scene frame `t` in the rectangle (0, 0, camera.width(), camera.height()) of `cr`.
void draw_frame(cairo_t* cr, const Camera& camera, const Scene& scene, const Floor& floor, std::size_t t,
                const Style& style);

// Which joints get a dot: not those nearer than 3.5 cm to their parent in the
// first frame (fingers, end sites), so that a hand reads as a hand, not a cluster.
std::vector<bool> dotted_joints(const Clip& clip);

// The joints at the ends of the hands and feet: of the joints named "hand",
// "foot" or "toe" (any case), those with no such joint below them.
std::vector<int> hand_and_foot_ends(const Skeleton& skeleton);

}  // namespace chor::render
