#include "render/stick_figure.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <numbers>

#include <fmt/format.h>

#include "motion/foot_plant.hpp"

namespace chor::render {

namespace {

constexpr double kHeadRadius = 0.09;      // metres, around the head joint
constexpr double kMinDottedBone = 0.035;  // metres: joints nearer their parent get no dot
constexpr double kEndedAlpha = 0.35;
// A joint moving further in one frame jumped (where one session part meets the next): no trail across it.
constexpr double kTrailJump = 0.3;  // metres

Vec3 joint(const Clip& clip, std::size_t frame, int j) {
  const float* p = clip.frame(frame) + static_cast<std::size_t>(j) * 3;
  return {p[0], p[1], p[2]};
}

void set_colour(cairo_t* cr, const Color& c, double alpha = 1) { cairo_set_source_rgba(cr, c.r, c.g, c.b, alpha); }

void line(cairo_t* cr, const Camera& cam, const Vec3& a, const Vec3& b) {
  const auto pa = cam.project(a), pb = cam.project(b);
  if (!pa || !pb) return;  // behind a perspective camera: not drawn rather than drawn wrong
  cairo_move_to(cr, pa->x, pa->y);
  cairo_line_to(cr, pb->x, pb->y);
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

void draw_grid(cairo_t* cr, const Camera& cam, const Floor& f, const Style& style) {
  cairo_set_line_width(cr, 1);
  set_colour(cr, style.grid);
  const int nx = static_cast<int>(std::lround((f.x1 - f.x0) / f.step)), nz = static_cast<int>(std::lround((f.z1 - f.z0) / f.step));
  for (int i = 0; i <= nx; ++i) line(cr, cam, {f.x0 + i * f.step, f.y, f.z0}, {f.x0 + i * f.step, f.y, f.z1});
  for (int k = 0; k <= nz; ++k) line(cr, cam, {f.x0, f.y, f.z0 + k * f.step}, {f.x1, f.y, f.z0 + k * f.step});
  cairo_stroke(cr);
}

// Each trail segment fades with its age, so the direction of travel reads at a glance.
void draw_trails(cairo_t* cr, const Camera& cam, const StickFigure& fig, std::size_t t, const Style& style, double width) {
  const std::size_t now = fig.frame_at(t);
  const std::size_t from = now >= style.trail_frames ? now - style.trail_frames : 0;
  cairo_set_line_width(cr, width);
  for (int j : fig.trail_joints)
    for (std::size_t k = from + 1; k <= now; ++k) {
      const float* a = fig.clip.frame(k - 1) + j * 3;
      if (point_distance(a, fig.clip.frame(k) + j * 3) > kTrailJump) continue;
      set_colour(cr, fig.colours[k], 0.65 * static_cast<double>(k - from) / static_cast<double>(now - from + 1));
      line(cr, cam, joint(fig.clip, k - 1, j), joint(fig.clip, k, j));
      cairo_stroke(cr);
    }
}

void draw_pose(cairo_t* cr, const Camera& cam, const StickFigure& fig, std::size_t t, const Style& style) {
  const std::size_t f = fig.frame_at(t);
  const Clip& clip = fig.clip;
  // A figure whose clip has ended stays, faded, where it stopped.
  set_colour(cr, fig.colours[f], t < clip.frames() ? 1.0 : kEndedAlpha);
  cairo_set_line_width(cr, style.bone_width(cam.width()));
  for (const auto& [parent, child] : clip.skeleton.bones()) line(cr, cam, joint(clip, f, parent), joint(clip, f, child));
  cairo_stroke(cr);
  const double r = style.joint_radius(cam.width());
  const std::vector<bool> dots = dotted_joints(clip);
  for (std::size_t j = 0; j < clip.joints(); ++j) {
    const Vec3 p = joint(clip, f, static_cast<int>(j));
    const auto q = cam.project(p);
    if (!q) continue;
    if (dots[j]) {
      cairo_new_sub_path(cr);
      cairo_arc(cr, q->x, q->y, r, 0, 2 * std::numbers::pi);
      cairo_fill(cr);
    }
    if (lower(clip.skeleton.names[j]) == "head") {  // a head reads as a person, not a graph
      cairo_new_sub_path(cr);
      cairo_arc(cr, q->x, q->y, kHeadRadius * cam.scale_at(p), 0, 2 * std::numbers::pi);
      cairo_stroke(cr);
    }
  }
}

void draw_text(cairo_t* cr, double x, double y, const std::string& text, double size) {
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size);
  cairo_move_to(cr, x, y);
  cairo_show_text(cr, text.c_str());
}

double text_size(const Camera& cam) { return std::max(8.0, cam.height() / 28.0); }

void draw_clock(cairo_t* cr, const Camera& cam, const Scene& scene, std::size_t t) {
  const double s = text_size(cam);
  cairo_set_source_rgb(cr, 0.25, 0.25, 0.25);
  draw_text(cr, s * 0.6, cam.height() - s * 0.6, fmt::format("{:.2f} s  (frame {})", t / scene.fps, t), s);
}

void draw_legend(cairo_t* cr, const Camera& cam, const Scene& scene) {
  const double s = text_size(cam);
  for (std::size_t i = 0; i < scene.legend.size(); ++i) {
    const double y = s * (1.4 + 1.3 * static_cast<double>(i));
    set_colour(cr, scene.legend[i].color);
    cairo_rectangle(cr, s * 0.6, y - s * 0.75, s * 0.8, s * 0.8);
    cairo_fill(cr);
    cairo_set_source_rgb(cr, 0.25, 0.25, 0.25);
    draw_text(cr, s * 1.8, y, scene.legend[i].label, s);
  }
}

}  // namespace

std::size_t Scene::frames() const {
  std::size_t n = 0;
  for (const StickFigure& f : figures) n = std::max(n, f.clip.frames());
  return n;
}

std::vector<const Clip*> Scene::clips() const {
  std::vector<const Clip*> out;
  for (const StickFigure& f : figures) out.push_back(&f.clip);
  return out;
}

Floor floor_under(const Scene& scene) {
  const BoundingBox box = scene_box(scene.clips());
  Floor f;
  f.y = box.min[1];
  bool any_foot = false;
  for (const StickFigure& fig : scene.figures)
    for (int j : foot_joints(fig.clip.skeleton))
      for (std::size_t t = 0; t < fig.clip.frames(); ++t) {
        const double y = fig.clip.frame(t)[j * 3 + 1];
        f.y = any_foot ? std::min(f.y, y) : y;
        any_foot = true;
      }
  // Grid lines on multiples of the step, half a metre beyond the footprint.
  f.x0 = std::floor((box.min[0] - 0.5) / f.step) * f.step;
  f.x1 = std::ceil((box.max[0] + 0.5) / f.step) * f.step;
  f.z0 = std::floor((box.min[2] - 0.5) / f.step) * f.step;
  f.z1 = std::ceil((box.max[2] + 0.5) / f.step) * f.step;
  return f;
}

void draw_frame(cairo_t* cr, const Camera& cam, const Scene& scene, const Floor& floor, std::size_t t,
                const Style& style) {
  release_fonts_at_exit();  // the clock and legend are text
  cairo_save(cr);
  cairo_rectangle(cr, 0, 0, cam.width(), cam.height());
  cairo_clip(cr);
  set_colour(cr, style.background);
  cairo_paint(cr);
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
  draw_grid(cr, cam, floor, style);
  if (style.trail_frames > 0)
    for (const StickFigure& fig : scene.figures) draw_trails(cr, cam, fig, t, style, style.bone_width(cam.width()));
  for (const StickFigure& fig : scene.figures) draw_pose(cr, cam, fig, t, style);
  if (style.clock) draw_clock(cr, cam, scene, t);
  if (style.legend) draw_legend(cr, cam, scene);
  cairo_restore(cr);
}

std::vector<bool> dotted_joints(const Clip& clip) {
  std::vector<bool> dots(clip.joints(), true);
  for (std::size_t j = 0; j < clip.joints() && clip.frames() > 0; ++j) {
    const int p = clip.skeleton.parents[j];
    if (p >= 0 && joint_distance(clip, 0, p, static_cast<int>(j)) < kMinDottedBone) dots[j] = false;
  }
  return dots;
}

std::vector<int> hand_and_foot_ends(const Skeleton& skeleton) {
  auto is_end_part = [&](std::size_t j) {
    const std::string n = lower(skeleton.names[j]);
    return n.find("hand") != std::string::npos || n.find("foot") != std::string::npos ||
           n.find("toe") != std::string::npos;
  };
  std::vector<bool> has_below(skeleton.size(), false);
  for (std::size_t j = 0; j < skeleton.size(); ++j) {
    if (!is_end_part(j)) continue;
    for (int p = skeleton.parents[j]; p >= 0; p = skeleton.parents[p]) has_below[p] = true;
  }
  std::vector<int> ends;
  for (std::size_t j = 0; j < skeleton.size(); ++j)
    if (is_end_part(j) && !has_below[j]) ends.push_back(static_cast<int>(j));
  return ends;
}

}  // namespace chor::render
