// A movement vocabulary drawn as a sheet (issue 32, chor render --vocabulary):
// a cell a symbol, each a strip of its prototype's poses, read back pixel by pixel.
#include <filesystem>

#include <cairo.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/atomic_file.hpp"
#include "common/errors.hpp"
#include "model/model.hpp"
#include "render/plot.hpp"
#include "render/video.hpp"
#include "render/vocabulary_sheet.hpp"
#include "render_util.hpp"
#include "test_util.hpp"
#include "vocabulary_run.hpp"

namespace chor::render {
namespace {

namespace fs = std::filesystem;

struct SurfaceOwner {
  cairo_surface_t* s;
  ~SurfaceOwner() { cairo_surface_destroy(s); }
};

// Pixels of the figure's colour in the rectangle (x, y, w, h).
int ink(cairo_surface_t* s, int x0, int y0, int w, int h) {
  int n = 0;
  for (int y = y0; y < y0 + h; ++y)
    for (int x = x0; x < x0 + w; ++x) n += test::near(test::pixel(s, x, y), palette(0), 0.05);
  return n;
}

TEST(VocabularySheet, EverySymbolIsAStripOfItsPrototypesPoses) {
  const model::Model m = model::load_run(test::vocabulary_run());
  const model::Vocabulary v = model::load_vocabulary(test::vocabulary_run());
  test::TempDir tmp;
  const fs::path out = tmp.path / "sheet.png";
  const VocabularySheet sheet{.poses = 4, .pose_width = 64, .pose_height = 100};
  write_vocabulary_sheet(out, v, test::vocabulary_run(), m.skeleton, sheet);
  const SurfaceOwner png{cairo_image_surface_create_from_png(out.c_str())};
  ASSERT_EQ(cairo_surface_status(png.s), CAIRO_STATUS_SUCCESS);
  const int cell_w = 4 * 64, cell_h = 100 + 20;
  const SheetLayout layout = sheet_layout(v.symbols.size(), cell_w, cell_h);
  ASSERT_EQ(cairo_image_surface_get_width(png.s), layout.columns * cell_w);
  ASSERT_EQ(cairo_image_surface_get_height(png.s), layout.rows * cell_h);
  std::vector<int> strips;
  for (std::size_t k = 0; k < v.symbols.size(); ++k) {
    const int x = static_cast<int>(k % layout.columns) * cell_w, y = static_cast<int>(k / layout.columns) * cell_h;
    for (int j = 0; j < 4; ++j)
      EXPECT_GT(ink(png.s, x + j * 64, y + 20, 64, 100), 40) << v.symbols[k].name << " pose " << j;
    EXPECT_EQ(ink(png.s, x, y, cell_w, 18), 0) << "the label band holds the name, not the figure";
    strips.push_back(ink(png.s, x, y + 20, cell_w, 100));
  }
  // Cells after the last symbol are left blank.
  const std::size_t cells = static_cast<std::size_t>(layout.columns * layout.rows);
  for (std::size_t k = v.symbols.size(); k < cells; ++k)
    EXPECT_EQ(ink(png.s, static_cast<int>(k % layout.columns) * cell_w, static_cast<int>(k / layout.columns) * cell_h,
                  cell_w, cell_h),
              0);
  EXPECT_NE(strips[0], strips[1]) << "two symbols, two prototypes";
}

TEST(VocabularySheet, AVocabularyWithoutPrototypesAndBadParametersAreRefused) {
  const model::Model m = model::load_run(test::vocabulary_run());
  model::Vocabulary v = model::load_vocabulary(test::vocabulary_run());
  test::TempDir tmp;
  EXPECT_THROW(write_vocabulary_sheet(tmp.path / "s.png", v, "run", m.skeleton, {.poses = 1}), ParameterError);
  for (model::Symbol& s : v.symbols) s.phrase.clear();
  v.joints = 0;
  test::expect_input_error([&] { write_vocabulary_sheet(tmp.path / "s.png", v, "run", m.skeleton, {}); },
                           "run/vocabulary.json", "prototypes");
  EXPECT_FALSE(fs::exists(tmp.path / "s.png"));
}

TEST(VocabularySheet, TheCliDrawsOneAndRefusesWhatItCannotDraw) {
  test::TempDir tmp;
  const std::string run = test::vocabulary_run().string();
  const auto r = test::run_chor("render --vocabulary " + run + " -o " + (tmp.path / "v.png").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("5 poses each"), std::string::npos) << r.output;
  EXPECT_GT(fs::file_size(tmp.path / "v.png"), 1000u);
  EXPECT_EQ(test::run_chor("render --vocabulary " + run + " -o " + (tmp.path / "v.mp4").string()).exit_code, 2);
  const auto solo = test::run_chor(std::string("render --vocabulary ") + CHOR_SOURCE_DIR + "/models/cmu-dance -o " +
                                   (tmp.path / "s.png").string());
  EXPECT_EQ(solo.exit_code, 2) << solo.output;
  EXPECT_NE(solo.output.find("render --vocabulary takes a movement vocabulary"), std::string::npos) << solo.output;
  EXPECT_EQ(test::run_chor("render -o " + (tmp.path / "n.png").string()).exit_code, 2) << "nothing to draw";
}

}  // namespace
}  // namespace chor::render
