// What the render tests share: small real clips and reading pixels back.
#pragma once
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <string>

#include <cairo.h>

#include "motion/clip_store.hpp"
#include "motion/import.hpp"
#include "motion/resample.hpp"
#include "render/stick_figure.hpp"
#include "test_util.hpp"

namespace chor::test {

// A real Kinect v2 recording (150 frames at 30 fps).
inline Clip wave_hand() { return read_motion_file(shared_data("kinect-v2/Ges01_wavehand.csv")); }

// `seconds` of it at `fps`, saved as a chor clip in `dir`; returns the .json path.
inline std::filesystem::path saved_clip(const std::filesystem::path& dir, double fps, double seconds,
                                        const std::string& name = "wave") {
  Clip clip = resample(wave_hand(), fps);
  clip = slice_frames(clip, 0, static_cast<std::size_t>(std::lround(fps * seconds)));
  clip.name = name;
  save_clip(clip, dir);
  return dir / (name + ".json");
}

inline render::Color pixel(cairo_surface_t* s, int x, int y) {
  const unsigned char* row = cairo_image_surface_get_data(s) + static_cast<std::size_t>(y) * cairo_image_surface_get_stride(s);
  const std::uint32_t v = reinterpret_cast<const std::uint32_t*>(row)[x];
  return {((v >> 16) & 255) / 255.0, ((v >> 8) & 255) / 255.0, (v & 255) / 255.0};
}

inline bool same(const render::Color& a, const render::Color& b) { return a.r == b.r && a.g == b.g && a.b == b.b; }

// Equal to within 8-bit rounding.
inline bool near(const render::Color& a, const render::Color& b, double tolerance = 1.5 / 255) {
  return std::abs(a.r - b.r) <= tolerance && std::abs(a.g - b.g) <= tolerance && std::abs(a.b - b.b) <= tolerance;
}

}  // namespace chor::test
