// The figures chor plot draws, built on plot.hpp: training curves from runs'
// logs, the paper's Figure 3 (every joint coordinate over time, one panel per
// clip) and Figure 4 (the spatial trajectories of a few joints).
#pragma once
#include <cmath>
#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include "motion/clip.hpp"
#include "render/plot.hpp"

namespace chor::render {

// ---- training curves --------------------------------------------------------

// One line of a run's log.jsonl; NaN where the line has no such figure.
struct LogPoint {
  double step = 0, loss = 0;
  double val_nll = NAN, val_mse = NAN;
};

struct RunLog {
  std::string name;       // the run folder's name
  std::string file;       // the log read
  bool mdn = true;        // the loss is an NLL per frame (else an MSE run's: the MSE per value, as val_mse)
  std::vector<LogPoint> points;
  std::size_t skipped = 0;  // lines that were not a usable record (a line cut by a crash, a blank line)
};

// A run folder (its log.jsonl, and config.json for the loss kind) or a log
// file itself. Unusable lines are skipped and counted; a log with none usable
// is an InputError naming the file.
RunLog read_run_log(const std::filesystem::path& run_or_log);

struct CurvesOptions {
  Scale scale = Scale::Linear;
  double from_step = 0;  // points before this step are left out
  std::string title = "Training curves";
};
// One panel "NLL per frame" (MDN runs: training loss and validation NLL) and
// one "MSE per value" (MSE runs' training MSE, every run's validation MSE),
// each only where some run has such figures; one colour per run.
Figure curves_figure(const std::vector<RunLog>& runs, const CurvesOptions& options);

// ---- Figure 3: joint coordinates over time ---------------------------------

struct TimeWindow {
  double start = 0;     // seconds into the clip
  double seconds = 60;  // how long
};
// Frames [first, last) of `clip` that the window covers. ParameterError
// (naming --start / --seconds) for a window that is empty or outside the clip.
std::pair<std::size_t, std::size_t> window_frames(const Clip& clip, const TimeWindow& window);

struct ClipPanel {
  std::string title;  // "MSE model", "MDN model"
  const Clip* clip;
};
// One panel per clip, stacked: every coordinate of every joint (joints x 3
// lines) against time; each panel's position axis fits its own clip, or with
// shared_y all of them.
Figure coordinates_figure(const std::vector<ClipPanel>& panels, const TimeWindow& window, bool shared_y = false,
                          const std::string& title = "Joint coordinates over time");

// ---- Figure 4: trajectories -------------------------------------------------

enum class View { ThreeQuarter, Top, Front, Side };
View parse_view(const std::string& text);  // ParameterError naming --view
std::string to_string(View view);

// Ten joints that show a dance (head, spine, elbows, hands, knees, feet) on a
// Kinect25 or CMU skeleton, as many of them as the skeleton has; the first ten
// joints on a skeleton with none of them.
std::vector<std::size_t> default_trajectory_joints(const Skeleton& skeleton);
// "Head,HandLeft,...": ParameterError naming --joints and listing the valid names for an unknown one.
std::vector<std::size_t> parse_joints(const Skeleton& skeleton, const std::string& text);

struct TrajectoryOptions {
  TimeWindow window{0, 30};
  std::vector<std::size_t> joints;  // empty: default_trajectory_joints
  View view = View::ThreeQuarter;
  std::string title = "Joint trajectories";
};
// The joints' paths over the window, one colour each, drawn to scale (equal
// aspect) in an orthographic view; a dot marks where each starts. The
// three-quarter view has no axes but a 0.5-m grid on the floor (the lowest
// height reached).
Figure trajectories_figure(const Clip& clip, const TrajectoryOptions& options);
// Where the view puts a point (x right, y up on the page).
std::pair<double, double> project(View view, double x, double y, double z);

}  // namespace chor::render
