#include "render/figures.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <sstream>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include "common/atomic_file.hpp"
#include "common/errors.hpp"

namespace chor::render {

namespace fs = std::filesystem;
using nlohmann::json;

// ---- training curves --------------------------------------------------------

namespace {

double number(const json& j, const char* key) {
  const auto it = j.find(key);
  return it != j.end() && it->is_number() ? it->get<double>() : NAN;
}

// The loss kind from config.json's train.model.loss; nullopt when it cannot be read.
std::optional<bool> config_says_mdn(const fs::path& config) {
  std::error_code ec;
  if (!fs::is_regular_file(config, ec)) return std::nullopt;
  const json c = json::parse(read_file(config), nullptr, false);
  if (!c.is_object()) return std::nullopt;
  const json* loss = nullptr;
  if (c.contains("train") && c["train"].is_object() && c["train"].contains("model") &&
      c["train"]["model"].is_object() && c["train"]["model"].contains("loss"))
    loss = &c["train"]["model"]["loss"];
  if (!loss) return true;  // runs from before MSE training existed are MDN runs
  if (!loss->is_string()) return std::nullopt;
  return loss->get<std::string>() != "mse";
}

}  // namespace

RunLog read_run_log(const fs::path& run_or_log) {
  std::error_code ec;
  const bool folder = fs::is_directory(run_or_log, ec);
  const fs::path log = folder ? run_or_log / "log.jsonl" : run_or_log;
  RunLog r;
  r.file = log.string();
  const fs::path run = folder ? run_or_log : log.parent_path();
  fs::path named = (folder ? run_or_log : run).lexically_normal();
  if (named.filename().empty()) named = named.parent_path();  // "runs/a/"
  r.name = named.filename().string();
  if (r.name.empty() || r.name == ".") r.name = log.stem().string();
  std::istringstream in(read_file(log));
  std::string line;
  bool any_val_nll = false, any_val_mse = false, any_negative = false;
  while (std::getline(in, line)) {
    const json j = json::parse(line, nullptr, false);
    LogPoint p;
    if (j.is_object()) {
      p.step = number(j, "step");
      p.loss = number(j, "loss");
      p.val_nll = number(j, "val_nll");
      p.val_mse = number(j, "val_mse");
    }
    if (!j.is_object() || !std::isfinite(p.step) || !std::isfinite(p.loss)) {
      if (line.find_first_not_of(" \t\r") != std::string::npos) ++r.skipped;
      continue;
    }
    any_val_nll |= std::isfinite(p.val_nll);
    any_val_mse |= std::isfinite(p.val_mse);
    any_negative |= p.loss < 0;
    r.points.push_back(p);
  }
  if (r.points.empty())
    throw InputError(log.string(), 0, "",
                     fmt::format("no usable log lines ({} unreadable): each needs numbers \"step\" and \"loss\"",
                                 r.skipped));
  const std::optional<bool> mdn = config_says_mdn(run / "config.json");
  // Without a readable config, the log tells: only MDN runs report a validation NLL or a negative loss.
  r.mdn = mdn ? *mdn : any_val_nll || any_negative || !any_val_mse;
  return r;
}

namespace {

Axis value_axis(const Range& range, Scale scale, const std::string& label) {
  const Range r = range.padded(0.05);
  Axis a{label, r.lo, r.hi, scale};
  if (scale == Scale::Symlog) {
    // Linear within a thousandth of the largest value: small values still spread out.
    const double big = std::max(std::abs(range.lo), std::abs(range.hi));
    a.linear_width = big > 0 ? std::pow(10.0, std::floor(std::log10(big * 1e-3))) : 1;
    // Pad in the symlog space, so the extremes do not sit on the frame.
    const double lo = a.forward(range.lo), hi = a.forward(range.hi), pad = std::max(hi - lo, 1e-9) * 0.05;
    a.lo = a.inverse(lo - pad);
    a.hi = a.inverse(hi + pad);
  }
  return a;
}

// A line of one figure of a log against step; an empty line when none is finite.
Line log_line(const RunLog& run, double from_step, double LogPoint::*field, Color colour, bool validation, Range& x,
              Range& y) {
  Line l;
  l.color = colour;
  l.width = validation ? 1.6 : 1.2;
  l.dashed = validation;
  l.markers = validation;
  for (const LogPoint& p : run.points) {
    const double v = p.*field;
    if (p.step < from_step || !std::isfinite(v)) continue;
    l.x.push_back(p.step);
    l.y.push_back(v);
    x.add(p.step);
    y.add(v);
  }
  return l;
}

struct CurvePanel {
  Panel panel;
  Range y;
};

void add_curve(CurvePanel& cp, const RunLog& run, const CurvesOptions& o, double LogPoint::*field, Color colour,
               bool validation, Range& x) {
  Line l = log_line(run, o.from_step, field, colour, validation, x, cp.y);
  if (l.x.empty()) return;
  cp.panel.lines.push_back(std::move(l));
  cp.panel.legend.push_back({fmt::format("{} {}", run.name, validation ? "validation" : "training"), colour,
                             validation, validation});
}

}  // namespace

Figure curves_figure(const std::vector<RunLog>& runs, const CurvesOptions& o) {
  CurvePanel nll, mse;
  nll.panel.title = "NLL per frame";
  mse.panel.title = "MSE per value (normalized units)";
  Range steps;
  std::size_t skipped = 0;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const RunLog& r = runs[i];
    const Color c = palette(i);
    if (r.mdn) {
      add_curve(nll, r, o, &LogPoint::loss, c, false, steps);
      add_curve(nll, r, o, &LogPoint::val_nll, c, true, steps);
    } else {
      add_curve(mse, r, o, &LogPoint::loss, c, false, steps);
    }
    add_curve(mse, r, o, &LogPoint::val_mse, c, true, steps);
    skipped += r.skipped;
  }
  if (steps.empty)
    throw ParameterError(fmt::format("--from-step: no logged step is at or after {:g}", o.from_step));
  Figure f;
  f.title = o.title;
  const Range sx = steps.lo == steps.hi ? steps.padded(0.05) : steps;
  for (CurvePanel* cp : {&nll, &mse}) {
    if (cp->panel.lines.empty()) continue;
    cp->panel.x = {"step", sx.lo, sx.hi};
    cp->panel.y = value_axis(cp->y, o.scale, o.scale == Scale::Symlog ? "symlog scale" : "");
    if (skipped) cp->panel.note = fmt::format("({} unreadable log line(s) skipped)", skipped);
    f.panels.push_back(std::move(cp->panel));
  }
  return f;
}

// ---- Figure 3 ----------------------------------------------------------------

std::pair<std::size_t, std::size_t> window_frames(const Clip& clip, const TimeWindow& w) {
  if (!(w.seconds > 0) || !std::isfinite(w.seconds)) throw ParameterError("--seconds: must be above 0");
  if (!(w.start >= 0) || !std::isfinite(w.start)) throw ParameterError("--start: must be 0 or more");
  const auto first = static_cast<std::size_t>(std::llround(w.start * clip.fps));
  if (first + 2 > clip.frames())
    throw ParameterError(fmt::format("--start: {:g} s leaves under 2 frames of {} ({} frames, {:.1f} s)", w.start,
                                     clip.name, clip.frames(), clip.seconds()));
  const double want = std::ceil(w.seconds * clip.fps - 1e-9) + 1;  // both ends of the window
  const std::size_t last = std::min(clip.frames(), first + static_cast<std::size_t>(want));
  return {first, last};
}

Figure coordinates_figure(const std::vector<ClipPanel>& panels, const TimeWindow& window, bool shared_y,
                          const std::string& title) {
  Figure f;
  f.title = title;
  Range all;
  std::vector<Range> own;
  for (const ClipPanel& cp : panels) {
    const Clip& c = *cp.clip;
    Range& y = own.emplace_back();
    const auto [first, last] = window_frames(c, window);
    Panel p;
    p.title = cp.title;
    const double shown = static_cast<double>(last - first) / c.fps;  // within a frame of the window: all of it
    p.note = fmt::format("{}: {} joints x 3 coordinates at {:g} fps{}", c.name, c.joints(), c.fps,
                         shown < window.seconds - 1e-9 ? fmt::format(", only {:.1f} s", shown) : "");
    p.x = {"time (s)", window.start, window.start + window.seconds};
    p.y.label = "position (m)";
    const std::size_t values = c.joints() * 3;
    for (std::size_t v = 0; v < values; ++v) {
      Line l;
      l.color = spectrum(v, values);
      l.width = 0.7;
      for (std::size_t t = first; t < last; ++t) {
        const double value = c.frame(t)[v];
        l.x.push_back(static_cast<double>(t) / c.fps);
        l.y.push_back(value);
        y.add(value);
        all.add(value);
      }
      p.lines.push_back(std::move(l));
    }
    f.panels.push_back(std::move(p));
  }
  for (std::size_t i = 0; i < f.panels.size(); ++i) {
    const Range r = (shared_y ? all : own[i]).padded(0.04);
    f.panels[i].y.lo = r.lo;
    f.panels[i].y.hi = r.hi;
  }
  return f;
}

// ---- Figure 4 ----------------------------------------------------------------

View parse_view(const std::string& text) {
  if (text == "three-quarter" || text == "3/4") return View::ThreeQuarter;
  if (text == "top") return View::Top;
  if (text == "front") return View::Front;
  if (text == "side") return View::Side;
  throw ParameterError(fmt::format("--view: '{}' is not one of three-quarter, top, front, side", text));
}

std::string to_string(View view) {
  switch (view) {
    case View::Top: return "top";
    case View::Front: return "front";
    case View::Side: return "side";
    default: return "three-quarter";
  }
}

std::vector<std::size_t> default_trajectory_joints(const Skeleton& s) {
  // Each role's name on Kinect25, then on the CMU skeleton.
  static const std::vector<std::vector<const char*>> roles = {
      {"Head", "head"},          {"SpineMid", "chest"},    {"ElbowLeft", "lForeArm"}, {"ElbowRight", "rForeArm"},
      {"HandLeft", "lHand"},     {"HandRight", "rHand"},   {"KneeLeft", "lShin"},     {"KneeRight", "rShin"},
      {"FootLeft", "lFoot"},     {"FootRight", "rFoot"}};
  std::vector<std::size_t> out;
  for (const auto& names : roles)
    for (const char* n : names)
      if (const auto j = s.find(n)) {
        out.push_back(*j);
        break;
      }
  if (out.empty())
    for (std::size_t j = 0; j < std::min<std::size_t>(10, s.size()); ++j) out.push_back(j);
  return out;
}

std::vector<std::size_t> parse_joints(const Skeleton& s, const std::string& text) {
  std::vector<std::size_t> out;
  std::stringstream in(text);
  std::string name;
  while (std::getline(in, name, ',')) {
    name.erase(0, name.find_first_not_of(' '));
    name.erase(name.find_last_not_of(' ') + 1);
    if (name.empty()) continue;
    const auto j = s.find(name);
    if (!j)
      throw ParameterError(fmt::format("--joints: no joint '{}' on this skeleton; its joints are {}", name,
                                       fmt::join(s.names, ", ")));
    if (std::find(out.begin(), out.end(), *j) == out.end()) out.push_back(*j);
  }
  if (out.empty()) throw ParameterError("--joints: name at least one joint");
  return out;
}

std::pair<double, double> project(View view, double x, double y, double z) {
  switch (view) {
    case View::Top: return {x, -z};   // from above, the front (+Z) at the bottom
    case View::Front: return {x, y};  // from +Z
    case View::Side: return {-z, y};  // from +X
    default: {
      // Orthographic, turned 35 degrees about Y, looking down by 25 degrees.
      const double az = 35 * M_PI / 180, el = 25 * M_PI / 180;
      const double sx = x * std::cos(az) - z * std::sin(az);
      const double depth = x * std::sin(az) + z * std::cos(az);  // towards the viewer
      return {sx, y * std::cos(el) - depth * std::sin(el)};
    }
  }
}

namespace {

// Lines of a grid of `step` metres on the floor (height `floor`) over [x0, x1] x [z0, z1], projected.
std::vector<Line> floor_grid(View view, double floor, double x0, double x1, double z0, double z1, double step,
                             Range& rx, Range& ry) {
  std::vector<Line> out;
  const Color grey{0.82, 0.82, 0.82};
  auto segment = [&](double ax, double az, double bx, double bz) {
    Line l;
    l.color = grey;
    l.width = 0.8;
    for (const auto& [px, pz] : {std::pair{ax, az}, std::pair{bx, bz}}) {
      const auto [sx, sy] = project(view, px, floor, pz);
      l.x.push_back(sx);
      l.y.push_back(sy);
      rx.add(sx);
      ry.add(sy);
    }
    out.push_back(std::move(l));
  };
  x0 = std::floor(x0 / step) * step;
  z0 = std::floor(z0 / step) * step;
  x1 = std::ceil(x1 / step) * step;
  z1 = std::ceil(z1 / step) * step;
  for (double gx = x0; gx <= x1 + 1e-9; gx += step) segment(gx, z0, gx, z1);
  for (double gz = z0; gz <= z1 + 1e-9; gz += step) segment(x0, gz, x1, gz);
  return out;
}

}  // namespace

Figure trajectories_figure(const Clip& clip, const TrajectoryOptions& o) {
  const std::vector<std::size_t> joints = o.joints.empty() ? default_trajectory_joints(clip.skeleton) : o.joints;
  const auto [first, last] = window_frames(clip, o.window);
  Panel p;
  p.title = fmt::format("{}, {:.1f} s from {:g} s", clip.name, static_cast<double>(last - first - 1) / clip.fps,
                        o.window.start);
  p.equal_aspect = true;
  Range rx, ry, wx, wz, floor;
  for (std::size_t t = first; t < last; ++t)
    for (std::size_t j = 0; j < clip.joints(); ++j) floor.add(clip.frame(t)[j * 3 + 1]);
  for (std::size_t k = 0; k < joints.size(); ++k) {
    const std::size_t j = joints[k];
    Line l, start;
    l.color = start.color = palette(k);
    l.width = 1.3;
    start.markers = true;
    for (std::size_t t = first; t < last; ++t) {
      const float* q = clip.frame(t) + j * 3;
      const auto [sx, sy] = project(o.view, q[0], q[1], q[2]);
      l.x.push_back(sx);
      l.y.push_back(sy);
      rx.add(sx);
      ry.add(sy);
      wx.add(q[0]);
      wz.add(q[2]);
    }
    start.x = {l.x.front()};
    start.y = {l.y.front()};
    p.lines.push_back(std::move(l));
    p.lines.push_back(std::move(start));
    p.legend.push_back({clip.skeleton.names[j], palette(k)});
  }
  if (o.view == View::ThreeQuarter) {
    std::vector<Line> grid = floor_grid(o.view, floor.lo, wx.lo, wx.hi, wz.lo, wz.hi, 0.5, rx, ry);
    p.lines.insert(p.lines.begin(), grid.begin(), grid.end());  // under the paths
    p.grid = false;
    p.x.ticks = p.y.ticks = false;
    p.note = "orthographic, 35 deg about the vertical, 25 deg from above; floor grid 0.5 m; dots: start";
  } else {
    static const char* labels[][2] = {{"X (m)", "-Z (m)"}, {"X (m)", "Y, up (m)"}, {"-Z (m)", "Y, up (m)"}};
    const int v = o.view == View::Top ? 0 : o.view == View::Front ? 1 : 2;
    p.x.label = labels[v][0];
    p.y.label = labels[v][1];
    p.note = fmt::format("{} view, to scale; dots: start", to_string(o.view));
  }
  const Range px = rx.padded(0.05), py = ry.padded(0.05);
  p.x.lo = px.lo;
  p.x.hi = px.hi;
  p.y.lo = py.lo;
  p.y.hi = py.hi;
  Figure f;
  f.title = o.title;
  f.width = 1000;
  f.height = 800;
  f.panels.push_back(std::move(p));
  return f;
}

}  // namespace chor::render
