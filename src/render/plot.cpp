#include "render/plot.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <memory>
#include <utility>
#include <stdexcept>

#include <cairo-svg.h>
#include <cairo.h>
#include <fmt/format.h>
#include <fontconfig/fontconfig.h>

#include "common/atomic_file.hpp"
#include "common/errors.hpp"

namespace chor::render {

namespace fs = std::filesystem;

Color palette(std::size_t i) {
  // Tableau's ten, which print and project well.
  static const Color colours[] = {{0.122, 0.467, 0.706}, {1.000, 0.498, 0.055}, {0.173, 0.627, 0.173},
                                  {0.839, 0.153, 0.157}, {0.580, 0.404, 0.741}, {0.549, 0.337, 0.294},
                                  {0.890, 0.467, 0.761}, {0.498, 0.498, 0.498}, {0.737, 0.741, 0.133},
                                  {0.090, 0.745, 0.812}};
  return colours[i % std::size(colours)];
}

Color spectrum(std::size_t i, std::size_t n) {
  // HSV with full saturation and 80 % value: bright enough on white, none too pale.
  const double h = 6.0 * static_cast<double>(i) / static_cast<double>(std::max<std::size_t>(n, 1));
  const double v = 0.8, f = h - std::floor(h);
  const double p = 0, q = v * (1 - f), t = v * f;
  switch (static_cast<int>(std::floor(h)) % 6) {
    case 0: return {v, t, p};
    case 1: return {q, v, p};
    case 2: return {p, v, t};
    case 3: return {p, q, v};
    case 4: return {t, p, v};
    default: return {v, p, q};
  }
}

void Range::add(double v) {
  if (!std::isfinite(v)) return;
  if (empty) {
    lo = hi = v;
    empty = false;
  } else {
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
}

Range Range::padded(double fraction) const {
  if (empty) return {0, 1, false};
  double pad = (hi - lo) * fraction;
  if (pad <= 0) pad = lo != 0 ? std::abs(lo) * fraction : 0.5;
  return {lo - pad, hi + pad, false};
}

std::vector<double> nice_ticks(double lo, double hi, int target) {
  if (!std::isfinite(lo) || !std::isfinite(hi) || hi <= lo || target < 1) return {};
  const double raw = (hi - lo) / target;
  const int exponent = static_cast<int>(std::floor(std::log10(raw)));
  const double decade = std::pow(10.0, exponent);
  double mantissa = 10;
  for (double m : {1.0, 2.0, 5.0})
    if (raw <= m * decade * 1.0000001) {
      mantissa = m;
      break;
    }
  const double step = mantissa * decade;
  // k * mantissa / 10^-exponent rounds to the nearest decimal (0.6, not 3 * 0.2 = 0.6000000000000001).
  const double divisor = exponent < 0 ? std::pow(10.0, -exponent) : 1;
  const double multiplier = exponent < 0 ? mantissa : step;
  std::vector<double> ticks;
  const double eps = step * 1e-9;
  for (double k = std::ceil((lo - eps) / step); k * step <= hi + eps; ++k) {
    const double v = k * multiplier / divisor;
    ticks.push_back(std::abs(v) < eps ? 0.0 : v);
  }
  return ticks;
}

std::string tick_label(double value, double step) {
  if (value == 0) return "0";
  const double mag = std::max(std::abs(value), std::abs(step));
  if (mag >= 1e6 || mag < 1e-4) return fmt::format("{:.3g}", value);
  const int decimals = step > 0 ? std::max(0, static_cast<int>(std::ceil(-std::log10(step) - 1e-9))) : 0;
  return fmt::format("{:.{}f}", value, decimals);
}

double Axis::forward(double v) const {
  if (scale == Scale::Linear) return v;
  return std::copysign(std::log10(1 + std::abs(v) / linear_width), v);
}

double Axis::inverse(double u) const {
  if (scale == Scale::Linear) return u;
  return std::copysign((std::pow(10.0, std::abs(u)) - 1) * linear_width, u);
}

Mapping::Mapping(const Rect& area, Axis x, Axis y, bool equal_aspect) : area_(area), x_(std::move(x)), y_(std::move(y)) {
  if (!(x_.hi > x_.lo)) x_.hi = x_.lo + 1;
  if (!(y_.hi > y_.lo)) y_.hi = y_.lo + 1;
  if (equal_aspect && x_.scale == Scale::Linear && y_.scale == Scale::Linear && area.w > 0 && area.h > 0) {
    const double per_px = std::max((x_.hi - x_.lo) / area.w, (y_.hi - y_.lo) / area.h);
    const double cx = (x_.lo + x_.hi) / 2, cy = (y_.lo + y_.hi) / 2;
    x_.lo = cx - per_px * area.w / 2;
    x_.hi = cx + per_px * area.w / 2;
    y_.lo = cy - per_px * area.h / 2;
    y_.hi = cy + per_px * area.h / 2;
  }
}

double Mapping::px(double x) const {
  const double lo = x_.forward(x_.lo), hi = x_.forward(x_.hi);
  return area_.x + (x_.forward(x) - lo) / (hi - lo) * area_.w;
}

double Mapping::py(double y) const {
  const double lo = y_.forward(y_.lo), hi = y_.forward(y_.hi);
  return area_.y + area_.h - (y_.forward(y) - lo) / (hi - lo) * area_.h;
}

namespace {

// Sizes scale with the figure, from 13-px text on a 1200 x 800 figure.
struct Style {
  double k;
  explicit Style(const Figure& f) : k(std::clamp(std::min(f.width / 1200.0, f.height / 800.0), 0.5, 4.0)) {}
  double font() const { return 13 * k; }
  double small() const { return 11 * k; }
  double title() const { return 17 * k; }
};

double legend_width(const Panel& p, const Style& s) {
  if (p.legend.empty()) return 0;
  std::size_t chars = 0;
  for (const LegendEntry& e : p.legend) chars = std::max(chars, e.label.size());
  return 0.6 * s.small() * static_cast<double>(chars) + 50 * s.k;
}

}  // namespace

std::vector<Mapping> layout(const Figure& figure) {
  const Style s(figure);
  const double top = (figure.title.empty() ? 10 : 40) * s.k + (figure.subtitle.empty() ? 0 : s.small() * 1.6);
  const double left = 80 * s.k, right = 20 * s.k, panel_top = 30 * s.k, panel_bottom = 50 * s.k;
  const std::size_t columns = static_cast<std::size_t>(std::max(1, figure.columns));
  const std::size_t rows = std::max<std::size_t>(1, (figure.panels.size() + columns - 1) / columns);
  const double height = (figure.height - top - 10 * s.k) / static_cast<double>(rows);
  const double width = static_cast<double>(figure.width) / static_cast<double>(columns);
  std::vector<Mapping> out;
  for (std::size_t i = 0; i < figure.panels.size(); ++i) {
    const Panel& p = figure.panels[i];
    const double x0 = width * static_cast<double>(i % columns), y0 = top + height * static_cast<double>(i / columns);
    Rect area{x0 + left, y0 + panel_top, width - left - right - legend_width(p, s), height - panel_top - panel_bottom};
    area.w = std::max(area.w, 10.0);
    area.h = std::max(area.h, 10.0);
    out.emplace_back(area, p.x, p.y, p.equal_aspect);
  }
  return out;
}

Format format_for(const fs::path& file, const std::string& flag) {
  std::string ext = file.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (ext == ".png") return Format::Png;
  if (ext == ".svg") return Format::Svg;
  throw ParameterError(fmt::format("{}: {} must end in .png or .svg (the extension picks the format)", flag,
                                   file.string()));
}

namespace {

void set_color(cairo_t* cr, const Color& c, double alpha = 1) { cairo_set_source_rgba(cr, c.r, c.g, c.b, alpha); }

const Color kInk{0.13, 0.13, 0.13}, kGrid{0.88, 0.88, 0.88}, kFrame{0.35, 0.35, 0.35};

enum class Align { Left, Centre, Right };

void text(cairo_t* cr, const std::string& t, double x, double y, double size, Align align = Align::Left,
          bool bold = false, double angle = 0) {
  cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL,
                         bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size);
  cairo_text_extents_t e;
  cairo_text_extents(cr, t.c_str(), &e);
  const double dx = align == Align::Left ? 0 : align == Align::Centre ? -e.x_advance / 2 : -e.x_advance;
  cairo_save(cr);
  cairo_translate(cr, x, y);
  cairo_rotate(cr, angle);
  cairo_move_to(cr, dx, 0);
  cairo_show_text(cr, t.c_str());
  cairo_restore(cr);
}

void stroke_style(cairo_t* cr, const Color& c, double width, bool dashed) {
  set_color(cr, c);
  cairo_set_line_width(cr, width);
  if (dashed) {
    const double d[] = {6 * width, 3 * width};
    cairo_set_dash(cr, d, 2, 0);
  } else {
    cairo_set_dash(cr, nullptr, 0, 0);
  }
}

}  // namespace

std::vector<double> axis_ticks(const Axis& a, int target) {
  if (a.scale == Scale::Linear && a.integers) {
    // A 1, 2 or 5 times a power of ten step of at least 1: whole numbers only (minutes, counts).
    const double raw = (a.hi - a.lo) / std::max(3, target);  // a narrow panel still gets three
    const double mag = std::pow(10.0, std::floor(std::log10(std::max(raw, 1e-12))));
    const double r = raw / mag;
    const double step = std::max(1.0, mag * (r < 1.5 ? 1 : r < 3.5 ? 2 : r < 7.5 ? 5 : 10));
    std::vector<double> out;
    for (double v = std::ceil(a.lo / step) * step; v <= a.hi; v += step) out.push_back(v);
    return out;
  }
  if (a.scale == Scale::Linear) return nice_ticks(a.lo, a.hi, target);
  // Powers of ten, and 2 and 5 times them where those alone would be too few (a range within a decade or two).
  auto candidates = [&](const std::vector<double>& mantissas) {
    std::vector<double> out;
    for (int sign : {-1, 1})
      for (int e = -12; e <= 12; ++e)
        for (double m : mantissas) {
          const double v = sign * m * std::pow(10.0, e);
          if (std::abs(v) >= a.linear_width && v >= a.lo && v <= a.hi) out.push_back(v);
        }
    if (a.lo <= 0 && a.hi >= 0) out.push_back(0);
    std::sort(out.begin(), out.end());
    return out;
  };
  std::vector<double> ticks = candidates({1});
  if (ticks.size() < 3) return candidates({1, 2, 5});
  // Thin out to about `target`: keep every n-th decade on each side.
  const std::size_t keep = std::max<std::size_t>(1, (ticks.size() + target - 1) / target);
  if (keep > 1) {
    std::vector<double> thin;
    for (double v : ticks)
      if (v == 0 || static_cast<long>(std::lround(std::log10(std::abs(v)))) % static_cast<long>(keep) == 0)
        thin.push_back(v);
    ticks = thin;
  }
  return ticks;
}

namespace {

std::string axis_tick_label(const Axis& a, double v, const std::vector<double>& ticks) {
  if (a.scale == Scale::Symlog) return fmt::format("{:g}", v);
  return tick_label(v, ticks.size() > 1 ? ticks[1] - ticks[0] : std::abs(v));
}

void draw_line(cairo_t* cr, const Mapping& m, const Line& l, const Style& s) {
  stroke_style(cr, l.color, l.width * s.k, l.dashed);
  bool open = false;
  double last_x = 0, last_y = 0;
  const std::size_t n = std::min(l.x.size(), l.y.size());
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(l.x[i]) || !std::isfinite(l.y[i])) {
      open = false;
      continue;
    }
    const double x = m.px(l.x[i]), y = m.py(l.y[i]);
    if (!open) {
      cairo_move_to(cr, x, y);
      open = true;
    } else if (std::abs(x - last_x) >= 0.5 || std::abs(y - last_y) >= 0.5 || i + 1 == n) {
      cairo_line_to(cr, x, y);  // points closer than half a pixel to the last add nothing
    } else {
      continue;
    }
    last_x = x;
    last_y = y;
  }
  cairo_stroke(cr);
  if (!l.markers) return;
  set_color(cr, l.color);
  for (std::size_t i = 0; i < n; ++i)
    if (std::isfinite(l.x[i]) && std::isfinite(l.y[i])) {
      cairo_new_sub_path(cr);
      cairo_arc(cr, m.px(l.x[i]), m.py(l.y[i]), 2.5 * s.k, 0, 2 * M_PI);
    }
  cairo_fill(cr);
}

void draw_axes(cairo_t* cr, const Mapping& m, const Panel& p, const Style& s) {
  const Rect& a = m.area();
  const std::vector<double> xt = m.x().ticks ? axis_ticks(m.x(), std::max(2, static_cast<int>(a.w / (90 * s.k))))
                                             : std::vector<double>{};
  const std::vector<double> yt = m.y().ticks ? axis_ticks(m.y(), std::max(2, static_cast<int>(a.h / (45 * s.k))))
                                             : std::vector<double>{};
  if (p.grid) {
    stroke_style(cr, kGrid, 1 * s.k, false);
    for (double v : xt) {
      cairo_move_to(cr, m.px(v), a.y);
      cairo_line_to(cr, m.px(v), a.y + a.h);
    }
    for (double v : yt) {
      cairo_move_to(cr, a.x, m.py(v));
      cairo_line_to(cr, a.x + a.w, m.py(v));
    }
    cairo_stroke(cr);
  }
  stroke_style(cr, kFrame, 1 * s.k, false);
  cairo_rectangle(cr, a.x, a.y, a.w, a.h);
  const double tick = 5 * s.k;
  for (double v : xt) {
    cairo_move_to(cr, m.px(v), a.y + a.h);
    cairo_line_to(cr, m.px(v), a.y + a.h + tick);
  }
  for (double v : yt) {
    cairo_move_to(cr, a.x, m.py(v));
    cairo_line_to(cr, a.x - tick, m.py(v));
  }
  cairo_stroke(cr);
  set_color(cr, kInk);
  for (double v : xt) text(cr, axis_tick_label(m.x(), v, xt), m.px(v), a.y + a.h + tick + s.small() * 1.2, s.small(), Align::Centre);
  for (double v : yt) text(cr, axis_tick_label(m.y(), v, yt), a.x - tick - 3 * s.k, m.py(v) + s.small() * 0.35, s.small(), Align::Right);
  if (!m.x().label.empty()) text(cr, m.x().label, a.x + a.w / 2, a.y + a.h + tick + s.font() * 2.6, s.font(), Align::Centre);
  if (!m.y().label.empty())
    text(cr, m.y().label, a.x - 62 * s.k, a.y + a.h / 2, s.font(), Align::Centre, false, -M_PI / 2);
  text(cr, p.title, a.x, a.y - 10 * s.k, s.font(), Align::Left, true);
  if (!p.note.empty()) {
    set_color(cr, kFrame);
    cairo_text_extents_t e;
    cairo_text_extents(cr, p.title.c_str(), &e);  // the title's face is still selected
    text(cr, p.note, a.x + e.x_advance + 12 * s.k, a.y - 10 * s.k, s.small());
  }
}

void draw_bands(cairo_t* cr, const Mapping& m, const Panel& p) {
  const Rect& a = m.area();
  for (const Band& b : p.bands) {
    // Clamped to the panel: an open end (infinite) reaches its edge.
    const double y_lo = std::clamp(m.py(std::max(b.lo, m.y().lo)), a.y, a.y + a.h);
    const double y_hi = std::clamp(m.py(std::min(b.hi, m.y().hi)), a.y, a.y + a.h);
    if (!(y_lo > y_hi)) continue;  // outside the axis, or NaN
    set_color(cr, b.color, b.alpha);
    cairo_rectangle(cr, a.x, y_hi, a.w, y_lo - y_hi);
    cairo_fill(cr);
  }
}

void draw_legend(cairo_t* cr, const Mapping& m, const Panel& p, const Style& s) {
  const Rect& a = m.area();
  const double x = a.x + a.w + 14 * s.k, row = s.small() * 1.6;
  double y = a.y + row / 2;
  for (const LegendEntry& e : p.legend) {
    if (e.band) {
      set_color(cr, e.color, 0.35);
      cairo_rectangle(cr, x, y - 5 * s.k, 26 * s.k, 10 * s.k);
      cairo_fill(cr);
    } else {
      stroke_style(cr, e.color, 2 * s.k, e.dashed);
      cairo_move_to(cr, x, y);
      cairo_line_to(cr, x + 26 * s.k, y);
      cairo_stroke(cr);
    }
    if (e.markers) {
      set_color(cr, e.color);
      cairo_arc(cr, x + 13 * s.k, y, 2.5 * s.k, 0, 2 * M_PI);
      cairo_fill(cr);
    }
    set_color(cr, kInk);
    text(cr, e.label, x + 32 * s.k, y + s.small() * 0.35, s.small());
    y += row;
  }
}

void draw(cairo_t* cr, const Figure& f) {
  const Style s(f);
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  set_color(cr, kInk);
  if (!f.title.empty()) text(cr, f.title, f.width / 2.0, 26 * s.k, s.title(), Align::Centre, true);
  if (!f.subtitle.empty()) {
    set_color(cr, kFrame);
    text(cr, f.subtitle, f.width / 2.0, (f.title.empty() ? 10 : 40) * s.k + s.small() * 0.6, s.small(), Align::Centre);
    set_color(cr, kInk);
  }
  const std::vector<Mapping> maps = layout(f);
  for (std::size_t i = 0; i < f.panels.size(); ++i) {
    const Panel& p = f.panels[i];
    const Mapping& m = maps[i];
    draw_bands(cr, m, p);
    draw_axes(cr, m, p, s);
    cairo_save(cr);
    cairo_rectangle(cr, m.area().x, m.area().y, m.area().w, m.area().h);
    cairo_clip(cr);
    cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
    for (const Line& l : p.lines) draw_line(cr, m, l, s);
    cairo_restore(cr);
    draw_legend(cr, m, p, s);
  }
}

cairo_status_t append(void* closure, const unsigned char* data, unsigned int length) {
  static_cast<std::string*>(closure)->append(reinterpret_cast<const char*>(data), length);
  return CAIRO_STATUS_SUCCESS;
}

struct SurfaceDeleter {
  void operator()(cairo_surface_t* s) const { cairo_surface_destroy(s); }
};
struct ContextDeleter {
  void operator()(cairo_t* c) const { cairo_destroy(c); }
};

void check(cairo_status_t status, const char* what) {
  if (status != CAIRO_STATUS_SUCCESS)
    throw std::runtime_error(fmt::format("cairo: {}: {}", what, cairo_status_to_string(status)));
}

// Cairo's text keeps fontconfig's configuration and cairo's font caches until
// the process ends. Released at exit (after every surface is gone), so that a
// leak checker (CI runs the tests and the program under LeakSanitizer) sees no leak.
struct ReleaseFontsAtExit {
  ~ReleaseFontsAtExit() {
    cairo_debug_reset_static_data();
    FcFini();
  }
};
}  // namespace

void release_fonts_at_exit() { static ReleaseFontsAtExit release; }

std::string render(const Figure& figure, Format format) {
  release_fonts_at_exit();
  if (figure.width < 1 || figure.height < 1 || figure.width > 20000 || figure.height > 20000)
    throw ParameterError(fmt::format("--size: {}x{} pixels is outside 1-20000 on a side", figure.width, figure.height));
  std::string bytes;
  std::unique_ptr<cairo_surface_t, SurfaceDeleter> surface(
      format == Format::Png ? cairo_image_surface_create(CAIRO_FORMAT_RGB24, figure.width, figure.height)
                            : cairo_svg_surface_create_for_stream(append, &bytes, figure.width, figure.height));
  check(cairo_surface_status(surface.get()), "surface");
  {
    std::unique_ptr<cairo_t, ContextDeleter> cr(cairo_create(surface.get()));
    draw(cr.get(), figure);
    check(cairo_status(cr.get()), "drawing");
  }
  if (format == Format::Png) {
    check(cairo_surface_write_to_png_stream(surface.get(), append, &bytes), "PNG");
  } else {
    cairo_surface_finish(surface.get());  // the SVG is complete only once finished
    check(cairo_surface_status(surface.get()), "SVG");
  }
  return bytes;
}

void write_figure(const Figure& figure, const fs::path& file) {
  const Format format = format_for(file);
  const std::string bytes = render(figure, format);
  if (file.has_parent_path()) fs::create_directories(file.parent_path());
  write_file_atomic(file, bytes);
}

}  // namespace chor::render
