// From drawn frames to files: a video through the ffmpeg program (mp4 with
// libx264, gif with a palette made from every frame), or a PNG contact sheet
// of evenly spaced frames. Every output is written to a temporary sibling with
// the same extension and renamed into place, so a failed or interrupted render
// never leaves a half-written file under the asked name.
#pragma once
#include <cstddef>
#include <filesystem>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <cairo.h>

namespace chor::render {

// The encoder (ffmpeg) is missing or failed: the message says why, with ffmpeg's own last words.
class EncoderError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class OutputKind { Mp4, Gif, Png };
// By the extension (any case); anything else is a ParameterError naming `flag`.
OutputKind output_kind(const std::filesystem::path& out, const std::string& flag = "-o");

struct SurfaceDeleter {
  void operator()(cairo_surface_t* s) const { cairo_surface_destroy(s); }
};
using Surface = std::unique_ptr<cairo_surface_t, SurfaceDeleter>;
// An RGB image surface; throws std::runtime_error if cairo cannot make one.
Surface make_surface(int width, int height);

// Draws frame `t` (of `frames`) onto `cr` in the rectangle (0, 0, width, height).
using DrawFrame = std::function<void(cairo_t* cr, std::size_t t)>;

struct VideoSettings {
  int width = 640, height = 480;
  double fps = 30;
  std::size_t frames = 0;
  std::string ffmpeg = "ffmpeg";  // looked up on PATH unless it holds a '/'
};

// Encodes frames 0..frames-1 to `out` (.mp4 or .gif). mp4 needs even sizes.
void encode_video(const std::filesystem::path& out, OutputKind kind, const VideoSettings& settings,
                  const DrawFrame& draw);

// The frames a contact sheet of `count` shows: evenly spaced, the first and the last included.
std::vector<std::size_t> sheet_frames(std::size_t frames, std::size_t count);

// Columns and rows for `count` cells of width x height: as near a 4:3 sheet as it goes.
struct SheetLayout {
  int columns = 1, rows = 1;
};
SheetLayout sheet_layout(std::size_t count, int width, int height);

// A grid of the given frames, each cell width x height, written as a PNG.
void write_contact_sheet(const std::filesystem::path& out, const std::vector<std::size_t>& frames, int width,
                         int height, const DrawFrame& draw);

// A surface as PNG bytes, written atomically.
void write_png(const std::filesystem::path& out, cairo_surface_t* surface);

}  // namespace chor::render
