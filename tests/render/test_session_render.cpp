// A real session folder (the shipped model's turn after the artist's phrase) is
// drawn with the artist's frames in one colour and the model's in another.
#include <gtest/gtest.h>

#include "generate/session.hpp"
#include "render/scene.hpp"
#include "render_util.hpp"

namespace chor::render {
namespace {

TEST(RenderScene, ASessionFolderShowsTheArtistsAndTheModelsPartsInTheirColours) {
  const test::TempDir tmp;
  // The shipped model: loading it is quicker than training a tiny one.
  const model::Model model = model::load_run(std::filesystem::path(CHOR_SOURCE_DIR) / "models/cmu-dance");
  const auto dir = tmp.path / "session";
  generate::Session s = generate::create_session(dir, model, generate::SessionMode::Alternating,
                                                 {test::shared_data("cmu-dance/salsa/02.bvh"), {100, 160}, {"60"}, "cm", {}});
  generate::Settings settings;
  settings.frames = 12;
  generate::continue_model(s, model, settings);
  std::vector<std::string> notes;
  const Scene scene = load_scene({{dir, {}}}, {}, notes);
  ASSERT_EQ(scene.figures.size(), 1u);
  const StickFigure& piece = scene.figures[0];
  ASSERT_EQ(piece.clip.frames(), 30u + 12u);  // 60 frames at 60 fps -> 30 at the model's 30, then B1
  ASSERT_EQ(scene.legend.size(), 2u);
  for (std::size_t t = 0; t < 30; ++t) EXPECT_TRUE(test::same(piece.colours[t], scene.legend[0].color)) << t;
  for (std::size_t t = 30; t < 42; ++t) EXPECT_TRUE(test::same(piece.colours[t], scene.legend[1].color)) << t;
  EXPECT_FALSE(test::same(scene.legend[0].color, scene.legend[1].color));
  EXPECT_TRUE(notes.empty());
}

}  // namespace
}  // namespace chor::render
