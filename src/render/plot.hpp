// A small line-chart helper on Cairo: data ranges, nice ticks, axes mapped to
// pixels (linear or symlog), lines, legends; figures of stacked panels written
// as PNG or SVG. The figures chor plot draws (figures.hpp) are built on it.
#pragma once
#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

namespace chor::render {

struct Color {
  double r = 0, g = 0, b = 0;
};
// Ten colours that are easy to tell apart (for runs and joints), repeating.
Color palette(std::size_t i);
// The i-th of n colours spread around the hue circle (for many lines).
Color spectrum(std::size_t i, std::size_t n);

// The smallest and largest finite values added; empty until one is.
struct Range {
  double lo = 0, hi = 0;
  bool empty = true;
  void add(double v);
  // Widened by `fraction` of its span on each side (a point gets +-0.5, or +-fraction of its size).
  Range padded(double fraction) const;
};

// Tick values at 1, 2 or 5 times a power of ten that cover [lo, hi] with about
// `target` steps, all inside [lo, hi]. Empty for an empty or non-finite range.
std::vector<double> nice_ticks(double lo, double hi, int target = 5);
// A tick's text with as many decimals as the step needs ("0.25", "-120", "1e+06").
std::string tick_label(double value, double step);

enum class Scale { Linear, Symlog };

struct Axis {
  std::string label;
  double lo = 0, hi = 1;  // data units
  Scale scale = Scale::Linear;
  double linear_width = 1;  // symlog: linear within +-linear_width, logarithmic outside
  bool ticks = true;
  bool integers = false;  // linear: ticks on whole numbers only (minutes, counts)
  // The value as the axis lays it out (symlog: sign(v) log10(1 + |v| / linear_width)).
  double forward(double v) const;
  double inverse(double u) const;
};

// The ticks an axis shows, about `target` of them: nice_ticks on a linear
// axis; on a symlog one 0 and powers of ten outside the linear part (every
// n-th decade when there are many; 2 and 5 times them too when under 3).
std::vector<double> axis_ticks(const Axis& axis, int target);

// A rectangle in pixels (y grows down).
struct Rect {
  double x = 0, y = 0, w = 0, h = 0;
  bool contains(double px, double py) const { return px >= x && px <= x + w && py >= y && py <= y + h; }
};

// Data to pixels in `area` (x right, y up). With equal_aspect a unit takes as
// many pixels on both axes: the tighter axis's range is widened around its middle.
class Mapping {
 public:
  Mapping(const Rect& area, Axis x, Axis y, bool equal_aspect = false);
  double px(double x) const;
  double py(double y) const;
  const Axis& x() const { return x_; }  // ranges after any widening
  const Axis& y() const { return y_; }
  const Rect& area() const { return area_; }

 private:
  Rect area_;
  Axis x_, y_;
};

struct Line {
  std::vector<double> x, y;  // NaN breaks the line
  Color color;
  double width = 1;  // pixels
  bool dashed = false;
  bool markers = false;  // a dot at every point
};

struct LegendEntry {
  std::string label;
  Color color;
  bool dashed = false, markers = false;
  bool band = false;  // a filled swatch (a Band's colour) instead of a line
};

// A horizontal strip [lo, hi] of the value axis, filled under the lines (a
// target's range); an infinite end reaches the panel's edge.
struct Band {
  double lo = 0, hi = 0;
  Color color;
  double alpha = 0.18;
};

struct Panel {
  std::string title;
  Axis x, y;
  bool equal_aspect = false;
  bool grid = true;  // light lines at the ticks
  std::vector<Band> bands;  // under the grid and lines
  std::vector<Line> lines;
  std::vector<LegendEntry> legend;  // drawn at the right of the plot area
  std::string note;                 // a line of small text under the title
};

// Panels in `columns` columns, filled row by row top to bottom, one title
// (and an optional line of small text under it) above them all.
struct Figure {
  std::string title, subtitle;
  std::vector<Panel> panels;
  int columns = 1;
  int width = 1200, height = 800;  // pixels (SVG: points)
};

// Where each panel's data are drawn, in pixels: what render() maps to.
std::vector<Mapping> layout(const Figure& figure);

enum class Format { Png, Svg };
// From the file name's extension (.png or .svg, any case); ParameterError naming `flag` otherwise.
Format format_for(const std::filesystem::path& file, const std::string& flag = "-o");

// The figure as the bytes of a PNG or SVG file.
std::string render(const Figure& figure, Format format);
// Rendered in the format the extension names, written atomically (parent folders made).
void write_figure(const Figure& figure, const std::filesystem::path& file);

// Releases fontconfig's and cairo's font caches when the process exits, so
// that a leak checker sees none. Call before drawing text (once is enough).
void release_fonts_at_exit();

}  // namespace chor::render
