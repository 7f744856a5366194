#include "render/vocabulary_sheet.hpp"

#include <fmt/format.h>

#include "common/errors.hpp"
#include "render/camera.hpp"
#include "render/stick_figure.hpp"
#include "render/video.hpp"

namespace chor::render {

namespace {

constexpr int kLabelHeight = 20;  // pixels above a strip for its symbol's name

// Symbol k's prototype as a one-figure scene.
Scene prototype_scene(const model::Vocabulary& v, std::size_t k, const Skeleton& skeleton) {
  StickFigure figure;
  figure.clip = model::prototype_clip(v, k, skeleton);
  figure.colours.assign(figure.clip.frames(), palette(0));
  Scene scene;
  scene.fps = v.fps;
  scene.figures.push_back(std::move(figure));
  return scene;
}

void draw_label(cairo_t* cr, const model::Vocabulary& v, const model::Symbol& s) {
  const double share = v.phrases > 0 ? 100.0 * static_cast<double>(s.count) / static_cast<double>(v.phrases) : 0.0;
  cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_BOLD);
  cairo_set_font_size(cr, 13);
  cairo_move_to(cr, 6, 15);
  cairo_show_text(cr, s.name.c_str());
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, 11);
  cairo_move_to(cr, 52, 15);
  cairo_show_text(cr, fmt::format("{:.1f} % of phrases, spread {:.2f}", share, s.spread).c_str());
}

// Symbol k's strip: its poses side by side, each seen by one camera fitted to the whole phrase.
void draw_strip(cairo_t* cr, const model::Vocabulary& v, std::size_t k, const Skeleton& skeleton,
                const VocabularySheet& sheet) {
  const Scene scene = prototype_scene(v, k, skeleton);
  const Clip& phrase = scene.figures.front().clip;
  const Camera camera(bounding_box(phrase),
                      {sheet.pose_width, sheet.pose_height, 30 + facing_yaw_deg(phrase), 10, false, 0.08});
  const Floor floor = floor_under(scene);
  Style style;
  style.clock = style.legend = false;
  const std::vector<std::size_t> frames = sheet_frames(phrase.frames(), static_cast<std::size_t>(sheet.poses));
  cairo_set_source_rgb(cr, style.background.r, style.background.g, style.background.b);
  cairo_paint(cr);
  for (std::size_t j = 0; j < frames.size(); ++j) {
    cairo_save(cr);
    cairo_translate(cr, static_cast<double>(j) * sheet.pose_width, kLabelHeight);
    cairo_rectangle(cr, 0, 0, sheet.pose_width, sheet.pose_height);
    cairo_clip(cr);
    draw_frame(cr, camera, scene, floor, frames[j], style);
    cairo_restore(cr);
  }
  draw_label(cr, v, v.symbols[k]);
  cairo_set_source_rgb(cr, 0.75, 0.75, 0.72);  // the cell's edge, between symbols
  cairo_set_line_width(cr, 1);
  cairo_rectangle(cr, 0.5, 0.5, sheet.poses * sheet.pose_width - 1, sheet.pose_height + kLabelHeight - 1);
  cairo_stroke(cr);
}

}  // namespace

void write_vocabulary_sheet(const std::filesystem::path& out, const model::Vocabulary& v,
                            const std::filesystem::path& run, const Skeleton& skeleton, const VocabularySheet& sheet) {
  if (sheet.poses < 2 || sheet.poses > 12) throw ParameterError(fmt::format("--sheet {}: 2 to 12 poses a symbol", sheet.poses));
  if (sheet.pose_width < 32 || sheet.pose_height < 32)
    throw ParameterError("--size: a pose needs 32 pixels a side or more");
  if (v.joints != static_cast<int>(skeleton.size()) || v.symbols.empty() || v.symbols.front().phrase.empty())
    throw InputError((run / "vocabulary.json").string(), 0, "prototypes",
                     "holds no prototype phrases on the model's skeleton (a run trained before them): train it again");
  std::vector<std::size_t> cells(v.symbols.size());
  for (std::size_t k = 0; k < cells.size(); ++k) cells[k] = k;
  write_contact_sheet(out, cells, sheet.poses * sheet.pose_width, sheet.pose_height + kLabelHeight,
                      [&](cairo_t* cr, std::size_t k) {
                        cairo_rectangle(cr, 0, 0, sheet.poses * sheet.pose_width, sheet.pose_height + kLabelHeight);
                        cairo_clip(cr);
                        draw_strip(cr, v, k, skeleton, sheet);
                      });
}

}  // namespace chor::render
