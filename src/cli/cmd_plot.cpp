// chor plot: figures as PNG or SVG (the extension of -o picks): training
// curves from runs' logs, the paper's Figure 3 (joint coordinates over time,
// MSE model above, MDN model below), Figure 4 (joint trajectories) and the
// quality benchmark of a chor eval report.
#include <cmath>
#include <cstdio>
#include <filesystem>

#include <fmt/format.h>

#include "cli/commands.hpp"
#include "cli/motion_files.hpp"
#include "common/atomic_file.hpp"
#include "common/errors.hpp"
#include "generate/generate.hpp"
#include "motion/import.hpp"
#include "render/figures.hpp"
#include "render/quality_plot.hpp"

namespace chor::cli {

namespace fs = std::filesystem;

namespace {

// What every plot shares: the output, its size, the title, the clip-reading flags.
struct Common {
  std::string output, size, title;
  std::vector<std::string> fps_in;
  std::string units = "cm";
  bool quiet = false, keep_height = false;
};

void add_common(CLI::App* cmd, Common& c, bool reads_motion) {
  cmd->add_option("-o,--output", c.output, "Figure to write: FILE.png or FILE.svg")->required();
  cmd->add_option("--size", c.size, "WIDTHxHEIGHT in pixels (SVG: points)");
  cmd->add_option("--title", c.title, "Title above the figure");
  cmd->add_flag("-q,--quiet", c.quiet, "No progress lines on stderr");
  if (!reads_motion) return;
  cmd->add_option("--fps-in", c.fps_in, "A BVH or Kinect CSV recording's frame rate (N or PATTERN=N), as chor import "
                  "(CMU salsa: 60); a chor clip keeps its own");
  cmd->add_option("--units", c.units, "BVH length unit: m, cm, mm, in or ft")->capture_default_str();
  cmd->add_flag("--keep-height", c.keep_height,
                "A BVH or Kinect CSV recording's own heights (by default it stands on the floor, as chor import puts it)");
}

// "1200x800" into the figure; ParameterError naming --size.
void apply_size(const Common& c, render::Figure& f) {
  if (!c.title.empty()) f.title = c.title;
  if (c.size.empty()) return;
  int w = 0, h = 0;
  char x = 0, rest = 0;
  if (std::sscanf(c.size.c_str(), "%d%c%d%c", &w, &x, &h, &rest) != 3 || (x != 'x' && x != 'X') || w < 100 ||
      h < 100 || w > 20000 || h > 20000)
    throw ParameterError(fmt::format("--size: '{}' is not WIDTHxHEIGHT with each 100-20000 (e.g. 1600x900)", c.size));
  f.width = w;
  f.height = h;
}

void finish(const Common& c, render::Figure f) {
  apply_size(c, f);
  render::write_figure(f, c.output);
  fmt::print("wrote {} ({}x{})\n", c.output, f.width, f.height);
}

ImportOptions motion_options(const Common& c) { return generate::import_options({{}, {}, c.fps_in, c.units, {}, c.keep_height}); }

Clip read_clip(const Common& c, const std::string& file) {
  if (!fs::exists(file)) throw InputError(file, 0, "", "no such file");
  return read_motion_file(file, motion_options(c));
}

// ---- curves -----------------------------------------------------------------

struct CurvesArgs {
  Common common;
  std::vector<std::string> runs;
  std::string scale = "linear";
  double from_step = 0;
};

void run_curves(const CurvesArgs& a) {
  render::format_for(a.common.output);
  render::CurvesOptions o;
  o.scale = a.scale == "symlog" ? render::Scale::Symlog : render::Scale::Linear;
  o.from_step = a.from_step;
  std::vector<render::RunLog> logs;
  for (const std::string& run : a.runs) {
    logs.push_back(render::read_run_log(run));
    const render::RunLog& l = logs.back();
    if (!a.common.quiet)
      fmt::print(stderr, "log    {}: {} points ({} run){}\n", l.file, l.points.size(), l.mdn ? "MDN" : "MSE",
                 l.skipped ? fmt::format(", {} unreadable line(s) skipped", l.skipped) : "");
  }
  finish(a.common, render::curves_figure(logs, o));
}

// ---- coordinates (Figure 3) -------------------------------------------------

struct CoordinatesArgs {
  Common common;
  std::string mse, mdn;                     // clips
  std::string model, baseline, prime;       // or runs to generate from
  std::string checkpoint = "best";
  std::uint64_t seed = 1;
  render::TimeWindow window{0, 60};
  bool shared_y = false;
};

// One continuation of the prime by `run`, long enough for the window.
Clip generate_minute(const CoordinatesArgs& a, const std::string& run, std::string& title) {
  const model::Model model = model::load_run(run, a.checkpoint);
  const PrimeSpec spec = parse_prime(a.prime);
  const Clip prime = generate::read_prime(model, spec.file, spec.range, motion_options(a.common));
  generate::Settings s;
  s.frames = static_cast<long>(std::ceil((a.window.start + a.window.seconds) * model.fps)) + 1;
  s.seed = a.seed;
  s.validate();
  const bool mdn = model.network.layout.config.head == nn::HeadKind::Mdn;
  title = fmt::format("{} ({})", mdn ? "MDN model" : "MSE model", fs::path(run).lexically_normal().string());
  if (!a.common.quiet)
    fmt::print(stderr, "generate {} frames ({:.0f} s at {:g} fps) with {}\n", s.frames,
               static_cast<double>(s.frames) / model.fps, model.fps, run);
  return generate::continuations(model, prime, s).front();
}

void run_coordinates(const CoordinatesArgs& a) {
  render::format_for(a.common.output);
  const bool clips = !a.mse.empty() || !a.mdn.empty();
  const bool runs = !a.model.empty() || !a.baseline.empty() || !a.prime.empty();
  if (clips == runs)
    throw ParameterError("--mse/--mdn: give two clips (--mse CLIP --mdn CLIP), or two runs and a prime "
                         "(--model RUN --baseline MSE_RUN --prime FILE[:START-END])");
  Clip top, bottom;
  std::string top_title = "MSE model", bottom_title = "MDN model";
  if (clips) {
    if (a.mse.empty() || a.mdn.empty()) throw ParameterError("--mse/--mdn: give both clips");
    top = read_clip(a.common, a.mse);
    bottom = read_clip(a.common, a.mdn);
  } else {
    if (a.model.empty() || a.baseline.empty() || a.prime.empty())
      throw ParameterError("--model/--baseline/--prime: give all three to generate the two minutes");
    top = generate_minute(a, a.baseline, top_title);
    bottom = generate_minute(a, a.model, bottom_title);
  }
  render::Figure f = render::coordinates_figure({{top_title, &top}, {bottom_title, &bottom}}, a.window, a.shared_y);
  f.height = 900;
  finish(a.common, std::move(f));
}

// ---- trajectories (Figure 4) ------------------------------------------------

struct TrajectoriesArgs {
  Common common;
  std::string clip, joints, view = "three-quarter";
  render::TimeWindow window{0, 30};
};

void run_trajectories(const TrajectoriesArgs& a) {
  render::format_for(a.common.output);
  render::TrajectoryOptions o;
  o.view = render::parse_view(a.view);
  o.window = a.window;
  const Clip clip = read_clip(a.common, a.clip);
  if (!a.joints.empty()) o.joints = render::parse_joints(clip.skeleton, a.joints);
  finish(a.common, render::trajectories_figure(clip, o));
}

// ---- quality (chor eval's per-minute figures and targets) -------------------

struct QualityArgs {
  Common common;
  std::string eval;
};

void run_quality(const QualityArgs& a) {
  render::format_for(a.common.output);
  if (!fs::exists(a.eval)) throw InputError(a.eval, 0, "", "no such file");
  const nlohmann::json j = nlohmann::json::parse(read_file(a.eval), nullptr, false);
  if (j.is_discarded()) throw InputError(a.eval, 0, "", "is not JSON (a report of chor eval -o)");
  finish(a.common, render::quality_figure(j, a.eval));
}

void add_window(CLI::App* cmd, render::TimeWindow& w) {
  cmd->add_option("--seconds", w.seconds, "Seconds shown")->capture_default_str();
  cmd->add_option("--start", w.start, "Seconds into the clip where the figure starts")->capture_default_str();
}

}  // namespace

void add_plot_command(CLI::App& app) {
  CLI::App* plot = app.add_subcommand("plot", "Draw figures as PNG or SVG: training curves, joint coordinates "
                                              "(the paper's Figure 3), joint trajectories (Figure 4), quality");
  plot->require_subcommand(1);

  auto c = std::make_shared<CurvesArgs>();
  CLI::App* curves = plot->add_subcommand("curves", "Training and validation loss against step, from runs' log.jsonl");
  curves->add_option("runs", c->runs, "Run folders (or log.jsonl files), overlaid")->required();
  curves->add_option("--scale", c->scale, "Value axis: linear, or symlog (logarithmic away from 0, for NLLs "
                                          "that fall from hundreds to below zero)")
      ->capture_default_str()
      ->check(CLI::IsMember({"linear", "symlog"}));
  curves->add_option("--from-step", c->from_step, "Leave out the points before this step (the first steps' "
                                                   "large losses)")
      ->capture_default_str();
  add_common(curves, c->common, false);
  curves->callback([c] { run_curves(*c); });

  auto k = std::make_shared<CoordinatesArgs>();
  CLI::App* coords = plot->add_subcommand(
      "coordinates", "Every joint coordinate against time: the MSE model's clip above, the MDN model's below");
  coords->add_option("--mse", k->mse, "Clip of the MSE model (chor clip .json, .npy clip, BVH or Kinect CSV)");
  coords->add_option("--mdn", k->mdn, "Clip of the MDN model");
  coords->add_option("--model", k->model, "Or: an MDN run to generate from");
  coords->add_option("--baseline", k->baseline, "... and an MSE run (chor train --loss mse)");
  coords->add_option("--prime", k->prime, "... and the phrase both continue, FILE[:START-END]");
  coords->add_option("--checkpoint", k->checkpoint, "With --model: best or latest")
      ->capture_default_str()
      ->check(CLI::IsMember({"best", "latest"}));
  coords->add_option("--seed", k->seed, "With --model: the sampling seed")->capture_default_str();
  coords->add_flag("--shared-y", k->shared_y, "One position axis for both panels (default: each fits its clip)");
  add_window(coords, k->window);
  add_common(coords, k->common, true);
  coords->callback([k] { run_coordinates(*k); });

  auto t = std::make_shared<TrajectoriesArgs>();
  CLI::App* traj = plot->add_subcommand("trajectories", "The paths of a few joints through space, one colour each");
  traj->add_option("clip", t->clip, "Clip (chor clip .json, BVH or Kinect CSV)")->required();
  traj->add_option("--joints", t->joints,
                   "Comma-separated joint names (default: head, spine, elbows, hands, knees, feet)");
  traj->add_option("--view", t->view, "three-quarter, top (the floor plane), front or side")->capture_default_str();
  add_window(traj, t->window);
  add_common(traj, t->common, true);
  traj->callback([t] { run_trajectories(*t); });

  auto q = std::make_shared<QualityArgs>();
  CLI::App* quality = plot->add_subcommand(
      "quality", "The quality benchmark of a chor eval report: each measure over the minutes, real dance's level "
                 "and the target");
  quality->add_option("eval", q->eval, "eval.json (chor eval -o)")->required();
  add_common(quality, q->common, false);
  quality->callback([q] { run_quality(*q); });
}

}  // namespace chor::cli
