#include "motion/kinect_csv.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <iterator>
#include <limits>
#include <string_view>
#include <vector>

#include <fmt/format.h>

#include "common/atomic_file.hpp"
#include "common/errors.hpp"

namespace chor {

namespace {

constexpr std::size_t kJoints = 25;
constexpr std::size_t kColumns = 1 + kJoints * 4;  // timestamp, then x, y, z, state per joint
constexpr double kTicksPerSecond = 1e7;
constexpr double kDefaultFps = 30;
// Bounds on the frames that gap filling may create, so that one absurd
// timestamp cannot make us allocate gigabytes.
constexpr double kMaxSlotsPerRow = 100;
constexpr double kMaxSlots = 10'000'000;

// One line of the file, as read.
struct Row {
  std::int64_t ticks = 0;
  std::size_t line = 0;
  std::array<float, kJoints * 3> pos{};
  std::array<std::uint8_t, kJoints> state{};
};

std::string_view trim(std::string_view s) {
  const auto blank = [](char c) { return c == ' ' || c == '\t'; };
  while (!s.empty() && blank(s.front())) s.remove_prefix(1);
  while (!s.empty() && blank(s.back())) s.remove_suffix(1);
  return s;
}

// Quotes a value for a message, shortened so a hostile line cannot bloat it.
std::string quoted(std::string_view s) {
  constexpr std::size_t kMax = 32;
  if (s.size() <= kMax) return fmt::format("'{}'", s);
  return fmt::format("'{}...'", s.substr(0, kMax));
}

std::string joint_name(std::size_t j) { return kinect25_skeleton().names[j]; }

// "column 23 (ElbowLeft.y)": 1-based, as a spreadsheet shows it.
std::string coordinate_field(std::size_t j, std::size_t axis) {
  return fmt::format("column {} ({}.{})", 2 + 4 * j + axis, joint_name(j), "xyz"[axis]);
}

std::string state_field(std::size_t j) { return fmt::format("trackingState of {}", joint_name(j)); }

// Splits on commas into `out`; a single trailing comma (the Labanotation
// Suite's recorder ends every line with one) does not start a column.
// Returns the column count; stops storing after kColumns so that a line of a
// million commas costs one pass.
std::size_t split_columns(std::string_view line, std::array<std::string_view, kColumns>& out) {
  if (!line.empty() && line.back() == ',') line.remove_suffix(1);
  std::size_t count = 0;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    const std::size_t end = comma == std::string_view::npos ? line.size() : comma;
    if (count < kColumns) out[count] = line.substr(start, end - start);
    ++count;
    if (comma == std::string_view::npos) return count;
    start = comma + 1;
  }
}

class RowParser {
 public:
  RowParser(const std::string& file, std::size_t line) : file_(file), line_(line) {}

  Row parse(std::string_view text) const {
    std::array<std::string_view, kColumns> cols;
    const std::size_t found = split_columns(text, cols);
    if (found != kColumns)
      fail("", fmt::format("expected {} columns (a timestamp, then x, y, z, trackingState for each of {} joints), "
                           "found {}",
                           kColumns, kJoints, found));
    Row row;
    row.line = line_;
    row.ticks = ticks(cols[0]);
    for (std::size_t j = 0; j < kJoints; ++j) {
      for (std::size_t axis = 0; axis < 3; ++axis)
        row.pos[j * 3 + axis] = coordinate(cols[1 + 4 * j + axis], j, axis);
      row.state[j] = state(cols[4 + 4 * j], j);
    }
    return row;
  }

 private:
  [[noreturn]] void fail(const std::string& field, const std::string& what) const {
    throw InputError(file_, line_, field, what);
  }

  std::int64_t ticks(std::string_view raw) const {
    const std::string_view s = trim(raw);
    std::int64_t v = 0;
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    if (ec == std::errc::result_out_of_range) fail("timestamp", fmt::format("{} is out of range", quoted(s)));
    if (ec != std::errc() || end != s.data() + s.size())
      fail("timestamp", fmt::format("{} is not an integer tick count", quoted(s)));
    return v;
  }

  float coordinate(std::string_view raw, std::size_t j, std::size_t axis) const {
    const std::string_view s = trim(raw);
    double v = 0;
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    if (ec == std::errc::result_out_of_range) fail(coordinate_field(j, axis), fmt::format("{} is out of range", quoted(s)));
    if (ec != std::errc() || end != s.data() + s.size())
      fail(coordinate_field(j, axis), fmt::format("{} is not a number", quoted(s)));
    if (!std::isfinite(v)) fail(coordinate_field(j, axis), fmt::format("{} is not finite (NaN or infinity)", quoted(s)));
    // A finite double past float's range would be undefined behaviour to convert.
    if (std::abs(v) > std::numeric_limits<float>::max())
      fail(coordinate_field(j, axis), fmt::format("{} is out of range", quoted(s)));
    return static_cast<float>(v);
  }

  std::uint8_t state(std::string_view raw, std::size_t j) const {
    const std::string_view s = trim(raw);
    int v = -1;
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    if (ec != std::errc() || end != s.data() + s.size() || v < 0 || v > 2)
      fail(state_field(j), fmt::format("{} is not 0 (not tracked), 1 (inferred) or 2 (tracked)", quoted(s)));
    return static_cast<std::uint8_t>(v);
  }

  const std::string& file_;
  std::size_t line_;
};

// Reads every non-blank line; LF or CRLF; line numbers count blank lines too.
std::vector<Row> parse_rows(const std::string& text, const std::string& name) {
  std::vector<Row> rows;
  const std::string_view all(text);
  std::size_t line_no = 0;
  for (std::size_t start = 0; start < all.size();) {
    const std::size_t nl = all.find('\n', start);
    const std::size_t end = nl == std::string_view::npos ? all.size() : nl;
    std::string_view line = all.substr(start, end - start);
    start = end + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (trim(line).empty()) continue;
    Row row = RowParser(name, line_no).parse(line);
    if (!rows.empty() && row.ticks <= rows.back().ticks)
      throw InputError(name, line_no, "timestamp",
                       fmt::format("{} is not after the previous frame's {} (line {}); timestamps must increase",
                                   row.ticks, rows.back().ticks, rows.back().line));
    rows.push_back(row);
  }
  return rows;
}

// Ticks between two rows; unsigned so that no int64 pair can overflow.
double ticks_between(const Row& a, const Row& b) {
  return static_cast<double>(static_cast<std::uint64_t>(b.ticks) - static_cast<std::uint64_t>(a.ticks));
}

double median(std::vector<double> v) {
  const std::size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid), v.end());
  if (v.size() % 2 == 1) return v[mid];
  return (v[mid] + *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid))) / 2;
}

// The frame period in ticks. The median delta finds the period roughly, but
// Kinect v2 deltas alternate ~329.3k, ~330.0k and ~340.7k ticks, so the median
// is ~1% short of the true 333.3k; used as is it drifts by half a frame in ~50
// frames, inventing dropped frames and merging real ones. So it only counts
// the frames each delta spans, and the period is the span over that count
// (twice, so that long gaps are counted with the better period).
double measure_period(const std::vector<Row>& rows) {
  if (rows.size() < 2) return kTicksPerSecond / kDefaultFps;
  std::vector<double> deltas;
  deltas.reserve(rows.size() - 1);
  for (std::size_t i = 1; i < rows.size(); ++i) deltas.push_back(ticks_between(rows[i - 1], rows[i]));
  double period = median(deltas);
  const double span = ticks_between(rows.front(), rows.back());
  for (int pass = 0; pass < 2; ++pass) {
    double frames = 0;
    for (double d : deltas) frames += std::round(d / period);
    if (frames < 1) break;  // cannot happen (the largest delta is at least the median), but never divide by 0
    period = span / frames;
  }
  return period;
}

// The frame slot of every row: round((t - t0) / period). Non-decreasing, as
// the timestamps increase.
std::vector<std::size_t> assign_slots(const std::vector<Row>& rows, double period, const std::string& name) {
  const double limit = std::min(kMaxSlots, kMaxSlotsPerRow * static_cast<double>(rows.size()));
  std::vector<std::size_t> slots;
  slots.reserve(rows.size());
  for (const Row& row : rows) {
    const double slot = std::round(ticks_between(rows.front(), row) / period);
    if (!(slot < limit))
      throw InputError(name, row.line, "timestamp",
                       fmt::format("timestamp gap too large: frame {:.0f} at {:.3f} fps is more than {} frames in "
                                   "for {} rows",
                                   slot, kTicksPerSecond / period, limit, rows.size()));
    slots.push_back(static_cast<std::size_t>(slot));
  }
  return slots;
}

void put_row(Clip& clip, std::size_t slot, const Row& row) {
  std::copy(row.pos.begin(), row.pos.end(), clip.frame(slot));
  std::copy(row.state.begin(), row.state.end(), clip.confidence.begin() + static_cast<std::ptrdiff_t>(slot * kJoints));
}

// Fills the slots strictly between real frames at slots a and b: positions
// linearly, state no better than Inferred since the sensor did not see it.
void fill_gap(Clip& clip, std::size_t a, const Row& ra, std::size_t b, const Row& rb) {
  for (std::size_t s = a + 1; s < b; ++s) {
    const double w = static_cast<double>(s - a) / static_cast<double>(b - a);
    float* out = clip.frame(s);
    for (std::size_t i = 0; i < ra.pos.size(); ++i)
      out[i] = static_cast<float>((1 - w) * ra.pos[i] + w * rb.pos[i]);
    for (std::size_t j = 0; j < kJoints; ++j)
      clip.confidence[s * kJoints + j] =
          std::min({ra.state[j], rb.state[j], static_cast<std::uint8_t>(Tracking::Inferred)});
  }
}

}  // namespace

Clip parse_kinect_csv(const std::string& text, const std::string& name) {
  const std::vector<Row> rows = parse_rows(text, name);
  if (rows.empty()) throw InputError(name, 0, "", "no frames");
  const double period = measure_period(rows);
  const std::vector<std::size_t> slots = assign_slots(rows, period, name);

  Clip clip;
  clip.name = std::filesystem::path(name).stem().string();
  clip.skeleton = kinect25_skeleton();
  clip.fps = kTicksPerSecond / period;
  clip.source = {name, "kinect-csv", clip.fps};
  const std::size_t frames = slots.back() + 1;
  clip.positions.assign(frames * kJoints * 3, 0.f);
  clip.confidence.assign(frames * kJoints, static_cast<std::uint8_t>(Tracking::NotTracked));

  put_row(clip, 0, rows[0]);
  std::size_t last = 0;  // index of the row that holds the latest filled slot
  for (std::size_t i = 1; i < rows.size(); ++i) {
    if (slots[i] == slots[last]) continue;  // same slot as an earlier row: keep the first
    fill_gap(clip, slots[last], rows[last], slots[i], rows[i]);
    put_row(clip, slots[i], rows[i]);
    last = i;
  }
  clip.validate();
  return clip;
}

Clip read_kinect_csv(const std::filesystem::path& path) { return parse_kinect_csv(read_file(path), path.string()); }

std::string format_kinect_csv(const Clip& clip) {
  clip.validate();
  if (!clip.skeleton.same_joints(kinect25_skeleton()))
    throw ParameterError(fmt::format("clip {}: Kinect v2 CSV needs the kinect25 skeleton, the clip has {} joints ({}...)",
                                     clip.name, clip.joints(), clip.skeleton.names[0]));
  if (!(clip.fps > 0)) throw ParameterError(fmt::format("clip {}: fps must be positive to write Kinect CSV", clip.name));
  std::string out;
  auto line = std::back_inserter(out);
  for (std::size_t t = 0; t < clip.frames(); ++t) {
    fmt::format_to(line, "{}", std::llround(static_cast<double>(t) * kTicksPerSecond / clip.fps));
    const float* p = clip.frame(t);
    for (std::size_t j = 0; j < kJoints; ++j) {
      const int state = clip.confidence.empty() ? static_cast<int>(Tracking::Tracked) : clip.confidence[t * kJoints + j];
      // Floats in their shortest exact form: the reader gets the same bits back.
      fmt::format_to(line, ",{},{},{},{}", p[j * 3], p[j * 3 + 1], p[j * 3 + 2], state);
    }
    out += '\n';
  }
  return out;
}

void write_kinect_csv(const Clip& clip, const std::filesystem::path& path) {
  write_file_atomic(path, format_kinect_csv(clip));
}

}  // namespace chor
