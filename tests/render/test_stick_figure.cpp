// A drawn frame shows the figure where the camera puts its joints, in its
// colour, and nothing but background away from it; session parts come out in
// the artist's and the model's colours.
#include <cmath>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/atomic_file.hpp"
#include "common/errors.hpp"
#include "render/scene.hpp"
#include "motion/resample.hpp"
#include "render/video.hpp"
#include "render_util.hpp"

namespace chor::render {
namespace {

using test::near;
using test::pixel;

// Distance from pixel centre (x, y) to the segment a-b.
double to_segment(double x, double y, const Point2& a, const Point2& b) {
  const double dx = b.x - a.x, dy = b.y - a.y, len2 = dx * dx + dy * dy;
  const double u = len2 > 0 ? std::clamp(((x - a.x) * dx + (y - a.y) * dy) / len2, 0.0, 1.0) : 0;
  return std::hypot(x - a.x - u * dx, y - a.y - u * dy);
}

struct Drawn {
  Surface surface;
  Camera camera;
};

Drawn draw(const Scene& scene, std::size_t t, const Style& style, int w = 160, int h = 120) {
  Camera cam(scene_box(scene.clips()), {w, h, 30, 15, false, 0.06});
  Surface s = make_surface(w, h);
  cairo_t* cr = cairo_create(s.get());
  draw_frame(cr, cam, scene, floor_under(scene), t, style);
  cairo_destroy(cr);
  cairo_surface_flush(s.get());
  return {std::move(s), cam};
}

Point2 joint_pixel(const Camera& cam, const Clip& clip, std::size_t t, std::size_t j) {
  const float* p = clip.frame(t) + j * 3;
  return *cam.project({p[0], p[1], p[2]});
}

Scene one_figure(const Color& colour) {
  Scene scene;
  StickFigure f;
  f.clip = test::wave_hand();
  f.colours.assign(f.clip.frames(), colour);
  scene.fps = f.clip.fps;
  scene.figures.push_back(std::move(f));
  return scene;
}

TEST(RenderFigure, JointsAreInTheFigureColourAndEverythingFarFromItIsBackground) {
  const Color colour{0.8, 0.1, 0.3};
  const Scene scene = one_figure(colour);
  Style style;
  style.clock = style.legend = false;
  style.grid = style.background;  // the floor is checked apart
  const std::size_t t = 40;
  const Drawn d = draw(scene, t, style);
  const Clip& clip = scene.figures[0].clip;
  const std::vector<bool> dots = dotted_joints(clip);
  EXPECT_GE(std::count(dots.begin(), dots.end(), true), 20);
  for (std::size_t j = 0; j < clip.joints(); ++j) {
    if (!dots[j]) continue;
    const Point2 p = joint_pixel(d.camera, clip, t, j);
    EXPECT_TRUE(near(pixel(d.surface.get(), static_cast<int>(p.x), static_cast<int>(p.y)), colour))
        << clip.skeleton.names[j];
  }
  const std::size_t head = *clip.skeleton.find("Head");
  const Point2 hp = joint_pixel(d.camera, clip, t, head);
  const float* hw = clip.frame(t) + head * 3;
  const double head_radius = 0.1 * d.camera.scale_at({hw[0], hw[1], hw[2]});
  int figure_pixels = 0;
  for (int y = 0; y < 120; ++y)
    for (int x = 0; x < 160; ++x) {
      double nearest = 1e9;
      for (const auto& [a, b] : clip.skeleton.bones())
        nearest = std::min(nearest, to_segment(x + 0.5, y + 0.5, joint_pixel(d.camera, clip, t, a),
                                               joint_pixel(d.camera, clip, t, b)));
      const Color px = pixel(d.surface.get(), x, y);
      figure_pixels += near(px, colour);
      if (nearest > 4 && std::hypot(x + 0.5 - hp.x, y + 0.5 - hp.y) > head_radius + 4) {
        ASSERT_TRUE(near(px, style.background)) << "stray ink at " << x << "," << y;
      }
    }
  EXPECT_GT(figure_pixels, 60);
}

TEST(RenderFigure, AFigureWhoseClipHasEndedStaysFaded) {
  const Color colour{0.1, 0.2, 0.9};
  const Scene scene = one_figure(colour);
  Style style;
  style.clock = style.legend = false;
  const std::size_t last = scene.figures[0].clip.frames() - 1;
  const Drawn during = draw(scene, last, style), after = draw(scene, last + 20, style);
  const Point2 p = joint_pixel(during.camera, scene.figures[0].clip, last, 0);
  EXPECT_TRUE(near(pixel(during.surface.get(), static_cast<int>(p.x), static_cast<int>(p.y)), colour));
  const Color faded = pixel(after.surface.get(), static_cast<int>(p.x), static_cast<int>(p.y));
  EXPECT_FALSE(near(faded, colour));
  EXPECT_FALSE(near(faded, style.background));
}

TEST(RenderFigure, TheFloorGridLiesUnderTheFeet) {
  const Scene scene = one_figure({0, 0, 0});
  const Floor floor = floor_under(scene);
  const Clip& clip = scene.figures[0].clip;
  double lowest = 1e9;
  for (const char* foot : {"FootLeft", "FootRight", "AnkleLeft", "AnkleRight"})
    for (std::size_t t = 0; t < clip.frames(); ++t) lowest = std::min<double>(lowest, clip.frame(t)[*clip.skeleton.find(foot) * 3 + 1]);
  EXPECT_DOUBLE_EQ(floor.y, lowest);
  const BoundingBox box = bounding_box(clip);
  EXPECT_LT(floor.x0, box.min[0]);
  EXPECT_GT(floor.x1, box.max[0]);
  EXPECT_LT(floor.z0, box.min[2]);
  EXPECT_GT(floor.z1, box.max[2]);
}

TEST(RenderFigure, TrailsFollowTheHandsAndFeet) {
  const std::vector<int> ends = hand_and_foot_ends(kinect25_skeleton());
  std::vector<std::string> names;
  for (int j : ends) names.push_back(kinect25_skeleton().names[j]);
  EXPECT_EQ(names, (std::vector<std::string>{"FootLeft", "FootRight", "HandTipLeft", "HandTipRight"}));
  // A trail puts ink where the hand was half a second ago.
  const Color colour{0.1, 0.2, 0.9};
  Scene scene = one_figure(colour);
  set_trail_joints(scene, {"HandRight"});
  Style style;
  style.clock = style.legend = false;
  style.trail_frames = 30;
  const Drawn with = draw(scene, 100, style);
  style.trail_frames = 0;
  const Drawn without = draw(scene, 100, style);
  const Clip& clip = scene.figures[0].clip;
  int changed = 0;
  for (std::size_t k = 85; k < 95; ++k) {
    const Point2 p = joint_pixel(with.camera, clip, k, *clip.skeleton.find("HandRight"));
    changed += !near(pixel(with.surface.get(), static_cast<int>(p.x), static_cast<int>(p.y)),
                     pixel(without.surface.get(), static_cast<int>(p.x), static_cast<int>(p.y)));
  }
  EXPECT_GE(changed, 5);
  EXPECT_THROW(set_trail_joints(scene, {"Tail"}), ParameterError);
}

// An export folder as chor session export writes it: piece.json/.npy and export.json.
std::filesystem::path write_export(const test::TempDir& tmp) {
  const auto dir = tmp.path / "export";
  std::filesystem::create_directories(dir);
  test::saved_clip(dir, 30, 2, "piece");
  const nlohmann::json manifest = {
      {"format", "chor.session-export"}, {"version", 1}, {"session", "/nowhere"}, {"mode", "alternating"}, {"fps", 30},
      {"outputs",
       {{{"name", "piece"}, {"files", {"piece.json", "piece.npy"}}, {"frames", 60},
         {"parts", {{{"id", "A1"}, {"frames", {0, 30}}}, {{"id", "B1"}, {"frames", {30, 60}}}}}}}}};
  write_file_atomic(dir / "export.json", manifest.dump());
  return dir;
}

TEST(RenderScene, HumanAndModelPartsOfASessionExportComeOutInTheirTwoColours) {
  const test::TempDir tmp;
  std::vector<std::string> notes;
  const Scene scene = load_scene({{write_export(tmp) / "", {}}}, {}, notes);  // a trailing slash, as a shell completes it
  ASSERT_EQ(scene.figures.size(), 1u);
  ASSERT_EQ(scene.legend.size(), 2u);
  EXPECT_EQ(scene.legend[0].label, "export: artist (A)");
  EXPECT_EQ(scene.legend[1].label, "export: model (B)");
  const Color human = scene.legend[0].color, model = scene.legend[1].color;
  EXPECT_FALSE(test::same(human, model));
  Style style;
  style.clock = style.legend = false;
  for (const auto& [t, colour] : {std::pair<std::size_t, Color>{10, human}, {45, model}}) {
    const Drawn d = draw(scene, t, style);
    const Point2 p = joint_pixel(d.camera, scene.figures[0].clip, t, *scene.figures[0].clip.skeleton.find("SpineMid"));
    EXPECT_TRUE(near(pixel(d.surface.get(), static_cast<int>(p.x), static_cast<int>(p.y)), colour)) << "frame " << t;
  }
}

TEST(RenderScene, SeveralFilesShareOneClockAndTakeTheirOwnColours) {
  const test::TempDir tmp;
  const auto a = test::saved_clip(tmp.path, 30, 2, "a"), b = test::saved_clip(tmp.path, 15, 3, "b");
  std::vector<std::string> notes;
  Scene scene = load_scene({{a, {}}, {b, {10, 40}}}, {}, notes);
  ASSERT_EQ(scene.figures.size(), 2u);
  EXPECT_EQ(scene.fps, 30);
  EXPECT_EQ(scene.figures[0].clip.frames(), 60u);
  EXPECT_EQ(scene.figures[1].clip.frames(), resampled_frame_count(30, 15, 30));  // its frames 10-39, resampled
  ASSERT_EQ(notes.size(), 1u);
  EXPECT_FALSE(test::same(scene.figures[0].colours[0], scene.figures[1].colours[0]));
  cut_scene(scene, 50, 1000);
  EXPECT_EQ(scene.frames(), 10u);
  EXPECT_THROW(cut_scene(scene, 10, 20), ParameterError);
}

TEST(RenderScene, UnreadableInputsNameTheFile) {
  const test::TempDir tmp;
  std::vector<std::string> notes;
  const auto missing = tmp.path / "missing.bvh";
  try {
    load_scene({{missing, {}}}, {}, notes);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), missing.string());
  }
  const auto dir = write_export(tmp);
  const std::string text = read_file(dir / "export.json");
  write_file_atomic(dir / "export.json", std::string(text).replace(text.find("[30,60]"), 7, "[30,99]"));
  try {
    load_scene({{dir, {}}}, {}, notes);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "outputs[0].parts[1].frames");
  }
  EXPECT_THROW(load_scene({{tmp.path, {}}}, {}, notes), InputError);  // a folder of neither kind
}

}  // namespace
}  // namespace chor::render
