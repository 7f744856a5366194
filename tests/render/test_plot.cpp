// chor plot: the chart helper (ticks, mapping, PNG/SVG output), the three
// figures built on it, and the verb's errors.
#include <cairo.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <memory>
#include <string>

#include <gtest/gtest.h>

#include "common/atomic_file.hpp"
#include "common/errors.hpp"
#include "motion/clip_store.hpp"
#include "motion/import.hpp"
#include "render/figures.hpp"
#include "render/plot.hpp"
#include "test_util.hpp"

namespace chor::render {
namespace {

namespace fs = std::filesystem;
using test::CliResult;
using test::run_chor;
using test::TempDir;

// A decoded PNG: pixels as 0x00RRGGBB.
struct Image {
  int width = 0, height = 0;
  std::vector<std::uint32_t> pixels;
  std::uint32_t at(double x, double y) const {
    return pixels[static_cast<std::size_t>(std::floor(y)) * width + static_cast<std::size_t>(std::floor(x))];
  }
};

Image decode_png(const std::string& bytes) {
  struct Reader {
    const std::string* bytes;
    std::size_t at = 0;
  } reader{&bytes};
  auto read = [](void* closure, unsigned char* data, unsigned int length) {
    auto* r = static_cast<Reader*>(closure);
    if (r->at + length > r->bytes->size()) return CAIRO_STATUS_READ_ERROR;
    std::memcpy(data, r->bytes->data() + r->at, length);
    r->at += length;
    return CAIRO_STATUS_SUCCESS;
  };
  cairo_surface_t* s = cairo_image_surface_create_from_png_stream(read, &reader);
  EXPECT_EQ(cairo_surface_status(s), CAIRO_STATUS_SUCCESS);
  Image img;
  img.width = cairo_image_surface_get_width(s);
  img.height = cairo_image_surface_get_height(s);
  const int stride = cairo_image_surface_get_stride(s);
  const unsigned char* data = cairo_image_surface_get_data(s);
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      std::uint32_t p;
      std::memcpy(&p, data + static_cast<std::size_t>(y) * stride + x * 4, 4);
      img.pixels.push_back(p & 0xffffff);
    }
  cairo_surface_destroy(s);
  return img;
}

constexpr std::uint32_t kWhite = 0xffffff;

int red(std::uint32_t p) { return (p >> 16) & 0xff; }
int green(std::uint32_t p) { return (p >> 8) & 0xff; }

// A 25-joint clip: constant frames (frozen), or every coordinate swinging.
Clip kinect_clip(const std::string& name, std::size_t frames, bool moving) {
  Clip c;
  c.name = name;
  c.skeleton = kinect25_skeleton();
  c.fps = 30;
  for (std::size_t t = 0; t < frames; ++t)
    for (std::size_t v = 0; v < 75; ++v)
      c.positions.push_back(static_cast<float>(0.02 * static_cast<double>(v) +
                                               (moving ? 0.3 * std::sin(0.2 * t + v) : 0.0)));
  return c;
}

TEST(PlotTicks, NiceStepsCoverTheRange) {
  EXPECT_EQ(nice_ticks(0, 1, 5), (std::vector<double>{0, 0.2, 0.4, 0.6, 0.8, 1.0}));
  EXPECT_EQ(nice_ticks(-123, 17, 5), (std::vector<double>{-100, -50, 0}));
  const std::vector<double> t = nice_ticks(0.013, 0.4, 4);  // step 0.1
  ASSERT_EQ(t.size(), 4u);
  EXPECT_NEAR(t[0], 0.1, 1e-12);
  EXPECT_NEAR(t[3], 0.4, 1e-12);
  EXPECT_TRUE(nice_ticks(3, 3).empty());
  EXPECT_TRUE(nice_ticks(0, NAN).empty());
  EXPECT_EQ(tick_label(0.25, 0.05), "0.25");
  EXPECT_EQ(tick_label(-120, 20), "-120");
  EXPECT_EQ(tick_label(0.1 + 0.2, 0.1), "0.3");
  EXPECT_EQ(tick_label(0, 0.1), "0");

  EXPECT_EQ(axis_ticks(Axis{"", 0, 1}, 5), nice_ticks(0, 1, 5));
  // Symlog: 0 and powers of ten; within a decade or two, 2 and 5 times them too.
  EXPECT_EQ(axis_ticks(Axis{"", -500, 2000, Scale::Symlog, 1}, 10),
            (std::vector<double>{-100, -10, -1, 0, 1, 10, 100, 1000}));
  EXPECT_EQ(axis_ticks(Axis{"", -180, -15, Scale::Symlog, 0.1}, 5), (std::vector<double>{-100, -50, -20}));
}

TEST(PlotMapping, DataToPixels) {
  const Mapping m({100, 50, 400, 200}, Axis{"", 0, 10}, Axis{"", -1, 1});
  EXPECT_DOUBLE_EQ(m.px(0), 100);
  EXPECT_DOUBLE_EQ(m.px(10), 500);
  EXPECT_DOUBLE_EQ(m.px(2.5), 200);
  EXPECT_DOUBLE_EQ(m.py(-1), 250);  // y grows up on the page
  EXPECT_DOUBLE_EQ(m.py(1), 50);
  EXPECT_DOUBLE_EQ(m.py(0), 150);

  // Equal aspect: a metre is as long across as up; the wider axis is widened around its middle.
  const Mapping e({0, 0, 400, 200}, Axis{"", 0, 1}, Axis{"", 0, 1}, true);
  EXPECT_DOUBLE_EQ(e.px(1) - e.px(0), e.py(0) - e.py(1));
  EXPECT_DOUBLE_EQ(e.px(0.5), 200);
  EXPECT_DOUBLE_EQ(e.py(0), 200);

  Axis s{"", -1000, 1000, Scale::Symlog, 1};
  EXPECT_DOUBLE_EQ(s.forward(0), 0);
  EXPECT_DOUBLE_EQ(s.forward(9), 1);
  EXPECT_DOUBLE_EQ(s.forward(-99), -2);
  EXPECT_NEAR(s.inverse(s.forward(-37)), -37, 1e-9);
  const Mapping sm({0, 0, 100, 300}, Axis{"", 0, 1}, s);
  EXPECT_DOUBLE_EQ(sm.py(0), 150);
}

Figure one_line_figure(Line line) {
  Figure f;
  f.width = 320;
  f.height = 240;
  Panel p;
  p.x = {"x", 0, 10};
  p.y = {"y", 0, 10};
  p.grid = false;
  p.lines.push_back(std::move(line));
  f.panels.push_back(p);
  return f;
}

TEST(PlotRender, PngHasTheSizeAndTheLineWhereTheDataSay) {
  Line diagonal{{0, 10}, {0, 10}, {1, 0, 0}, 2};
  const Figure f = one_line_figure(diagonal);
  const Image img = decode_png(render(f, Format::Png));
  ASSERT_EQ(img.width, 320);
  ASSERT_EQ(img.height, 240);
  const Mapping m = layout(f).at(0);
  const Rect& a = m.area();
  ASSERT_GT(a.w, 100);
  ASSERT_GT(a.h, 80);
  // In each of a few columns, the reddest pixel is on the row the line passes.
  for (double x : {2.0, 5.0, 7.5}) {
    const double px = m.px(x) + 0.5;
    int best_row = -1, best = -1;
    for (int row = static_cast<int>(a.y) + 2; row < static_cast<int>(a.y + a.h) - 2; ++row) {
      const std::uint32_t p = img.at(px, row);
      const int redness = red(p) - green(p);
      if (redness > best) {
        best = redness;
        best_row = row;
      }
    }
    EXPECT_GT(best, 150) << "no red line in column x=" << x;
    EXPECT_NEAR(best_row + 0.5, m.py(x), 2.0) << "x=" << x;
  }
  EXPECT_EQ(img.at(m.px(8), m.py(2)), kWhite);  // away from the line: background
}

TEST(PlotRender, SvgHasPaths) {
  const std::string svg = render(one_line_figure(Line{{0, 5, 10}, {1, 9, 3}, {0, 0, 1}}), Format::Svg);
  EXPECT_EQ(svg.rfind("<?xml", 0), 0u);
  EXPECT_NE(svg.find("<svg"), std::string::npos);
  EXPECT_NE(svg.find("<path"), std::string::npos);
  EXPECT_NE(svg.find("</svg>"), std::string::npos);
  EXPECT_NE(svg.find("width=\"320"), std::string::npos);
}

TEST(PlotRender, FormatFromTheExtension) {
  EXPECT_EQ(format_for("a/fig.png"), Format::Png);
  EXPECT_EQ(format_for("FIG.SVG"), Format::Svg);
  try {
    format_for("fig.pdf");
    FAIL() << "a .pdf was accepted";
  } catch (const ParameterError& e) {
    EXPECT_NE(std::string(e.what()).find("-o"), std::string::npos) << e.what();
  }
  EXPECT_THROW(format_for("fig"), ParameterError);
}

TEST(PlotRender, WritesAtomically) {
  TempDir tmp;
  const fs::path out = tmp.path / "sub" / "fig.png";
  write_figure(one_line_figure(Line{{0, 10}, {5, 5}, {0, 0, 0}}), out);
  std::ifstream in(out, std::ios::binary);
  std::string head(8, '\0');
  in.read(head.data(), 8);
  EXPECT_EQ(head, "\x89PNG\r\n\x1a\n");
  std::size_t files = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(out.parent_path())) ++files;
  EXPECT_EQ(files, 1u);  // no temporary left beside it
}

// The paper's Figure 3: the frozen (MSE) panel's lines are flat, the moving one's are not.
TEST(PlotFigures, FrozenClipGivesFlatLines) {
  const Clip frozen = kinect_clip("frozen", 61, false), moving = kinect_clip("moving", 61, true);
  Figure f = coordinates_figure({{"MSE model", &frozen}, {"MDN model", &moving}}, {0, 3}, true);
  ASSERT_EQ(f.panels.size(), 2u);
  EXPECT_EQ(f.panels[0].lines.size(), 75u);
  EXPECT_EQ(f.panels[0].lines[0].x.size(), 61u);  // all the clip has: 2 s at 30 fps, both ends
  EXPECT_DOUBLE_EQ(f.panels[0].y.lo, f.panels[1].y.lo);  // one position axis for both
  EXPECT_NE(f.panels[0].note.find("only"), std::string::npos);  // 3 s asked, 2 s there
  const Figure own = coordinates_figure({{"MSE model", &frozen}, {"MDN model", &moving}}, {0, 2});
  EXPECT_GT(own.panels[0].y.lo, own.panels[1].y.lo);  // each fits its clip
  for (Panel& p : f.panels) p.grid = false;  // no vertical grid lines between the columns compared
  f.width = 600;
  f.height = 500;
  const Image img = decode_png(render(f, Format::Png));
  const std::vector<Mapping> maps = layout(f);
  auto column = [&](const Mapping& m, double t) {
    std::vector<std::uint32_t> c;
    for (int row = static_cast<int>(m.area().y) + 2; row < static_cast<int>(m.area().y + m.area().h) - 2; ++row)
      c.push_back(img.at(m.px(t), row));
    return c;
  };
  auto drawn = [](const std::vector<std::uint32_t>& c) {
    return std::count_if(c.begin(), c.end(), [](std::uint32_t p) { return p != kWhite; });
  };
  const auto f1 = column(maps[0], 0.5), f2 = column(maps[0], 1.4);
  EXPECT_GT(drawn(f1), 20);  // the 75 lines are there
  EXPECT_EQ(f1, f2);         // and every one is on the same rows at both times
  const auto m1 = column(maps[1], 0.5), m2 = column(maps[1], 1.4);
  EXPECT_GT(drawn(m1), 20);
  EXPECT_NE(m1, m2);
}

TEST(PlotFigures, WindowOutsideTheClipIsAParameterError) {
  const Clip c = kinect_clip("short", 30, true);
  EXPECT_THROW(window_frames(c, {5, 1}), ParameterError);
  EXPECT_THROW(window_frames(c, {0, 0}), ParameterError);
  const auto [first, last] = window_frames(c, {0.5, 100});  // a long window takes what there is
  EXPECT_EQ(first, 15u);
  EXPECT_EQ(last, 30u);
}

TEST(PlotFigures, TrajectoriesOfTenJoints) {
  const std::vector<std::size_t> k = default_trajectory_joints(kinect25_skeleton());
  ASSERT_EQ(k.size(), 10u);
  EXPECT_EQ(kinect25_skeleton().names[k[0]], "Head");
  const Clip cmu = read_motion_file(test::shared_data("cmu-dance/standard.bvh"));
  const std::vector<std::size_t> c = default_trajectory_joints(cmu.skeleton);
  ASSERT_EQ(c.size(), 10u);
  EXPECT_EQ(cmu.skeleton.names[c[4]], "lHand");

  EXPECT_EQ(parse_joints(kinect25_skeleton(), "Head, HandLeft,Head"), (std::vector<std::size_t>{3, 7}));
  try {
    parse_joints(kinect25_skeleton(), "Head,Nose");
    FAIL() << "an unknown joint was accepted";
  } catch (const ParameterError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("--joints"), std::string::npos) << what;
    EXPECT_NE(what.find("Nose"), std::string::npos) << what;
    EXPECT_NE(what.find("HandTipRight"), std::string::npos) << what;  // the valid names are listed
  }

  EXPECT_EQ(project(View::Top, 1, 2, 3), (std::pair<double, double>{1, -3}));
  EXPECT_EQ(project(View::Front, 1, 2, 3), (std::pair<double, double>{1, 2}));
  EXPECT_EQ(project(View::Side, 1, 2, 3), (std::pair<double, double>{-3, 2}));
  EXPECT_THROW(parse_view("isometric"), ParameterError);

  // From above, a joint walking a 1-m square draws it to scale, its corners where the data say.
  Clip walk = kinect_clip("walk", 121, false);
  for (std::size_t t = 0; t <= 120; ++t) {
    const double s = static_cast<double>(t) / 30;  // one side a second
    const double x = s < 1 ? s : s < 2 ? 1 : s < 3 ? 3 - s : 0;
    const double z = s < 1 ? 0 : s < 2 ? s - 1 : s < 3 ? 1 : 4 - s;
    walk.frame(t)[3 * 3] = static_cast<float>(x);  // Head
    walk.frame(t)[3 * 3 + 2] = static_cast<float>(z);
  }
  TrajectoryOptions o;
  o.view = View::Top;
  o.joints = {3};
  o.window = {0, 4};
  Figure f = trajectories_figure(walk, o);
  f.panels[0].grid = false;
  EXPECT_EQ(f.panels[0].legend.size(), 1u);
  const Mapping m = layout(f).at(0);
  EXPECT_NEAR(m.px(1) - m.px(0), m.py(-1) - m.py(0), 1e-9);  // equal aspect
  const Image img = decode_png(render(f, Format::Png));
  const std::uint32_t blue = img.at(m.px(0.5), m.py(-1));  // the middle of the far side (z = 1 is up the page)
  EXPECT_NE(blue, kWhite);
  EXPECT_EQ(img.at(m.px(0.5), m.py(-0.5)), kWhite);  // the square's inside is empty
}

TEST(PlotLogs, SkipsCutLinesAndReadsTheKind) {
  TempDir tmp;
  const fs::path run = tmp.path / "mse-run";
  fs::create_directories(run);
  std::ofstream(run / "log.jsonl") << "{\"step\":10,\"loss\":0.4,\"loss_per_dim\":0.005}\n"
                                   << "{\"step\":20,\"loss\":0.3,\"loss_per_dim\":0.004,\"val_mse\":0.2}\n\n"
                                   << "{\"step\":30,\"loss\":0.2,\"loss_per_dim\":0.003}\n"
                                   << "{\"step\":40,\"lo";  // cut by a crash
  std::ofstream(run / "config.json") << R"({"train": {"model": {"loss": "mse"}}})";
  const RunLog log = read_run_log(run);
  EXPECT_EQ(log.name, "mse-run");
  EXPECT_FALSE(log.mdn);
  ASSERT_EQ(log.points.size(), 3u);
  EXPECT_EQ(log.skipped, 1u);
  EXPECT_DOUBLE_EQ(log.points[1].val_mse, 0.2);
  EXPECT_TRUE(std::isnan(log.points[0].val_mse));

  const Figure f = curves_figure({log}, {});
  ASSERT_EQ(f.panels.size(), 1u);  // an MSE run has no NLL panel
  EXPECT_EQ(f.panels[0].lines.size(), 2u);
  EXPECT_DOUBLE_EQ(f.panels[0].x.lo, 10);
  EXPECT_DOUBLE_EQ(f.panels[0].x.hi, 30);
  EXPECT_NE(f.panels[0].note.find("1 unreadable"), std::string::npos);

  const fs::path bad = tmp.file("log.jsonl", "not json\n{\"step\": 1}\n");
  try {
    read_run_log(bad);
    FAIL() << "a log without usable lines was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), bad.string());
  }
  EXPECT_THROW(read_run_log(tmp.path / "missing"), InputError);
}

TEST(PlotLogs, TheShippedRunsCurves) {
  const RunLog log = read_run_log(fs::path(CHOR_SOURCE_DIR) / "models" / "cmu-dance");
  EXPECT_TRUE(log.mdn);
  EXPECT_EQ(log.skipped, 0u);
  const Figure f = curves_figure({log}, {Scale::Symlog});
  ASSERT_EQ(f.panels.size(), 2u);  // NLL (training, validation) and validation MSE
  EXPECT_EQ(f.panels[0].lines.size(), 2u);
  EXPECT_EQ(f.panels[0].y.scale, Scale::Symlog);
  EXPECT_LT(f.panels[0].y.lo, -30);  // the NLL goes well below zero
  EXPECT_NE(render(f, Format::Svg).find("<path"), std::string::npos);
}

TEST(PlotCli, DrawsAndRefusesWithExitCodes) {
  TempDir tmp;
  const std::string model = (fs::path(CHOR_SOURCE_DIR) / "models" / "cmu-dance").string();
  const std::string out = (tmp.path / "curves.png").string();
  CliResult r = run_chor("plot curves " + model + " -o " + out + " -q");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(fs::exists(out));
  EXPECT_EQ(decode_png(read_file(out)).width, 1200);

  r = run_chor("plot curves " + model + " -o " + (tmp.path / "c.pdf").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("-o"), std::string::npos) << r.output;

  const fs::path bad = tmp.file("log.jsonl", "{\"step\":1,\"lo\n");
  r = run_chor("plot curves " + bad.string() + " -o " + out);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find(bad.string()), std::string::npos) << r.output;

  // A real Kinect recording (5 s): trajectories and both panels of Figure 3.
  const std::string csv = test::shared_data("kinect-v2/Ges01_wavehand.csv").string();
  const std::string svg = (tmp.path / "traj.svg").string();
  r = run_chor("plot trajectories " + csv + " --seconds 3 --view top --size 500x400 -o " + svg);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(read_file(svg).find("<svg"), std::string::npos);
  r = run_chor("plot trajectories " + csv + " --joints Head,Tail -o " + svg);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--joints"), std::string::npos) << r.output;
  r = run_chor("plot coordinates --mse " + csv + " --mdn " + csv + " --seconds 4 --size 600x500 -o " + out);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(decode_png(read_file(out)).height, 500);
  r = run_chor("plot coordinates --mse " + csv + " -o " + out);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  r = run_chor("plot coordinates --mse " + csv + " --mdn " + (tmp.path / "none.bvh").string() + " -o " + out);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  r = run_chor("plot coordinates --mse " + csv + " --mdn " + csv + " --start 60 -o " + out);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--start"), std::string::npos) << r.output;
  r = run_chor("plot trajectories " + csv + " --size 12 -o " + svg);
  EXPECT_EQ(r.exit_code, 2) << r.output;
}

}  // namespace
}  // namespace chor::render
