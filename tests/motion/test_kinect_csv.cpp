#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "common/errors.hpp"
#include "motion/kinect_csv.hpp"
#include "test_util.hpp"

namespace chor {
namespace {

constexpr double kNominalPeriod = 1e7 / 30;  // Kinect v2 ticks per frame

// --- the shared recordings, read independently of the importer ---

struct RawRow {
  std::int64_t ticks;
  std::vector<float> pos;           // 75
  std::vector<std::uint8_t> state;  // 25
};

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string item;
  std::istringstream in(s);
  while (std::getline(in, item, sep)) out.push_back(item);
  return out;
}

std::vector<RawRow> read_raw(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::vector<RawRow> rows;
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    const auto cols = split(line, ',');  // getline drops the trailing empty column
    EXPECT_EQ(cols.size(), 101u) << path;
    if (cols.size() != 101) continue;
    RawRow r{std::strtoll(cols[0].c_str(), nullptr, 10), {}, {}};
    for (int j = 0; j < 25; ++j) {
      for (int a = 0; a < 3; ++a) r.pos.push_back(static_cast<float>(std::strtod(cols[1 + 4 * j + a].c_str(), nullptr)));
      r.state.push_back(static_cast<std::uint8_t>(std::atoi(cols[4 + 4 * j].c_str())));
    }
    rows.push_back(r);
  }
  return rows;
}

// Each row's frame, counting a delta of ~2 nominal periods as one dropped frame.
std::vector<std::size_t> nominal_slots(const std::vector<RawRow>& rows) {
  std::vector<std::size_t> slots{0};
  for (std::size_t i = 1; i < rows.size(); ++i)
    slots.push_back(slots.back() +
                    static_cast<std::size_t>(std::llround(static_cast<double>(rows[i].ticks - rows[i - 1].ticks) /
                                                          kNominalPeriod)));
  return slots;
}

std::vector<std::filesystem::path> shared_kinect_files() {
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(test::shared_data("kinect-v2")))
    if (e.path().extension() == ".csv") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  return files;
}

// --- synthetic lines ---

// A 101-column line: joint j at (base + j, base + j + 0.25, base + j + 0.5), all
// exactly representable so that midpoints compare exactly.
std::string kinect_line(std::int64_t ticks, int base, int state = 2) {
  std::string s = std::to_string(ticks);
  for (int j = 0; j < 25; ++j) s += fmt::format(",{},{},{},{}", base + j, base + j + 0.25, base + j + 0.5, state);
  return s;
}

// `line` with its 1-based column `col` replaced by `value`.
std::string with_column(const std::string& line, std::size_t col, const std::string& value) {
  auto cols = split(line, ',');
  cols.at(col - 1) = value;
  std::string s = cols[0];
  for (std::size_t i = 1; i < cols.size(); ++i) s += "," + cols[i];
  return s;
}

std::string lines(const std::vector<std::string>& ls) {
  std::string s;
  for (const auto& l : ls) s += l + "\n";
  return s;
}

float at(const Clip& c, std::size_t t, std::size_t joint, std::size_t axis) { return c.frame(t)[joint * 3 + axis]; }
std::uint8_t state(const Clip& c, std::size_t t, std::size_t joint) { return c.confidence[t * 25 + joint]; }

void expect_input_error(const std::string& text, std::size_t line, const std::string& field, const std::string& what) {
  try {
    parse_kinect_csv(text, "dir/take.csv");
    ADD_FAILURE() << "accepted bad input; expected " << field << ": " << what;
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "dir/take.csv");
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_EQ(e.field(), field) << e.what();
    EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
  }
}

// --- the shared recordings ---

TEST(KinectCsv, ImportsEverySharedFileAt30Fps) {
  const auto files = shared_kinect_files();
  ASSERT_GE(files.size(), 6u);
  for (const auto& path : files) {
    SCOPED_TRACE(path.string());
    const Clip c = read_kinect_csv(path);
    EXPECT_EQ(c.joints(), 25u);
    EXPECT_TRUE(c.skeleton.same_joints(kinect25_skeleton()));
    EXPECT_GE(c.fps, 29.5);
    EXPECT_LE(c.fps, 30.5);
    // Measured from the whole span, not the (1% short) median delta.
    EXPECT_NEAR(c.fps, 30.0, 0.05);
    EXPECT_EQ(c.source.format, "kinect-csv");
    EXPECT_EQ(c.source.path, path.string());
    EXPECT_DOUBLE_EQ(c.source.fps, c.fps);
    EXPECT_EQ(c.name, path.stem().string());
    EXPECT_EQ(c.confidence.size(), c.frames() * 25);
    EXPECT_GT(c.seconds(), 4.0);
  }
}

TEST(KinectCsv, KeepsEveryRealFrameAndTrackingStateExactly) {
  std::size_t inferred = 0, not_tracked = 0;
  for (const auto& path : shared_kinect_files()) {
    SCOPED_TRACE(path.string());
    const auto raw = read_raw(path);
    ASSERT_GT(raw.size(), 100u);
    const auto slots = nominal_slots(raw);
    const Clip c = read_kinect_csv(path);
    ASSERT_EQ(c.frames(), slots.back() + 1);
    for (std::size_t i = 0; i < raw.size(); ++i) {
      for (std::size_t k = 0; k < 75; ++k) ASSERT_EQ(c.frame(slots[i])[k], raw[i].pos[k]) << "row " << i;
      for (std::size_t j = 0; j < 25; ++j) {
        ASSERT_EQ(state(c, slots[i], j), raw[i].state[j]) << "row " << i << " joint " << j;
        inferred += raw[i].state[j] == 1;
        not_tracked += raw[i].state[j] == 0;
      }
    }
  }
  // The recordings do have inferred joints (none is "not tracked"), so the
  // comparison above did check states other than Tracked.
  EXPECT_GT(inferred, 1000u);
  EXPECT_EQ(not_tracked, 0u);
}

TEST(KinectCsv, FirstLineOfKinectReaderFileHasInferredSpineBase) {
  const Clip c = read_kinect_csv(test::shared_data("kinect-v2/kinectreader_joints.csv"));
  // First line: 31867373716,0.0710328,-0.600598,0.978207,1,...
  EXPECT_EQ(state(c, 0, 0), static_cast<std::uint8_t>(Tracking::Inferred));
  EXPECT_EQ(at(c, 0, 0, 0), 0.0710328f);
  EXPECT_EQ(at(c, 0, 0, 1), -0.600598f);
  EXPECT_EQ(at(c, 0, 0, 2), 0.978207f);
  EXPECT_EQ(state(c, 0, 1), static_cast<std::uint8_t>(Tracking::Tracked));
}

TEST(KinectCsv, FillsSharedFilesOnlyWhereTimestampsSkipAFrame) {
  for (const auto& path : shared_kinect_files()) {
    SCOPED_TRACE(path.string());
    const auto raw = read_raw(path);
    const auto slots = nominal_slots(raw);
    const Clip c = read_kinect_csv(path);
    const std::size_t filled = c.frames() - raw.size();
    EXPECT_GE(filled, 1u);  // every recording drops a frame or more
    EXPECT_LE(filled, 5u);
    for (std::size_t i = 1; i < raw.size(); ++i) {
      for (std::size_t s = slots[i - 1] + 1; s < slots[i]; ++s) {
        for (std::size_t j = 0; j < 25; ++j) {
          EXPECT_LE(state(c, s, j), static_cast<std::uint8_t>(Tracking::Inferred));
          const float a = raw[i - 1].pos[j * 3], b = raw[i].pos[j * 3];
          EXPECT_GE(at(c, s, j, 0), std::min(a, b) - 1e-6f);
          EXPECT_LE(at(c, s, j, 0), std::max(a, b) + 1e-6f);
        }
      }
    }
  }
}

// --- synthetic files ---

TEST(KinectCsv, FillsDroppedFrameAtMidpointAsInferred) {
  // Frame 2 is missing: 0, 1, _, 3, 4. Joint 0 of row 3 is NotTracked.
  std::string row3 = with_column(kinect_line(1000000, 4), 5, "0");
  const Clip c = parse_kinect_csv(
      lines({kinect_line(0, 0), kinect_line(333333, 2), row3, kinect_line(1333333, 6, 1)}), "take.csv");
  ASSERT_EQ(c.frames(), 5u);
  EXPECT_NEAR(c.fps, 30.0, 1e-4);
  for (std::size_t j = 0; j < 25; ++j) {
    const float jf = static_cast<float>(j);
    EXPECT_EQ(at(c, 2, j, 0), 3 + jf);  // midpoint of 2 + j and 4 + j
    EXPECT_EQ(at(c, 2, j, 1), 3.25f + jf);
    EXPECT_EQ(at(c, 2, j, 2), 3.5f + jf);
    EXPECT_EQ(at(c, 1, j, 0), 2 + jf);  // real frames untouched
    EXPECT_EQ(at(c, 3, j, 0), 4 + jf);
    EXPECT_EQ(state(c, 2, j), j == 0 ? 0 : 1) << "joint " << j;
    EXPECT_EQ(state(c, 3, j), j == 0 ? 0 : 2);
    EXPECT_EQ(state(c, 4, j), 1);
  }
}

TEST(KinectCsv, FillsALongGapLinearly) {
  // 3 seconds without frames (90 periods) between two runs of 30 fps frames.
  std::vector<std::string> ls;
  const std::int64_t p = 333333;
  for (int i = 0; i < 5; ++i) ls.push_back(kinect_line(i * p, i));
  for (int i = 95; i < 100; ++i) ls.push_back(kinect_line(i * p, i));
  const Clip c = parse_kinect_csv(lines(ls), "gap.csv");
  ASSERT_EQ(c.frames(), 100u);
  EXPECT_NEAR(c.fps, 30.0, 1e-3);
  for (std::size_t t = 4; t <= 95; ++t) {
    EXPECT_NEAR(at(c, t, 0, 0), static_cast<float>(t), 1e-4) << t;
    EXPECT_EQ(state(c, t, 0), t == 4 || t == 95 ? 2 : 1) << t;
  }
}

TEST(KinectCsv, TwoFramesInOneSlotKeepTheFirst) {
  const Clip c = parse_kinect_csv(lines({kinect_line(0, 0), kinect_line(333333, 1), kinect_line(666667, 2),
                                         kinect_line(700000, 50), kinect_line(1000000, 3), kinect_line(1333333, 4)}),
                                  "dup.csv");
  ASSERT_EQ(c.frames(), 5u);
  for (std::size_t t = 0; t < 5; ++t) EXPECT_EQ(at(c, t, 0, 0), static_cast<float>(t)) << t;
}

TEST(KinectCsv, SingleFrameDefaultsTo30Fps) {
  const Clip c = parse_kinect_csv(kinect_line(42, 7, 1), "one.csv");
  EXPECT_EQ(c.frames(), 1u);
  EXPECT_DOUBLE_EQ(c.fps, 30.0);
  EXPECT_DOUBLE_EQ(c.source.fps, 30.0);
  EXPECT_EQ(at(c, 0, 24, 2), 31.5f);
  EXPECT_EQ(state(c, 0, 24), 1);
}

TEST(KinectCsv, AcceptsCrlfBlankLinesSpacesAndTrailingCommas) {
  const std::string padded = with_column(with_column(kinect_line(333333, 1), 1, " 333333 "), 2, "\t1 ");
  const std::string text = "\r\n" + kinect_line(0, 0) + ",\r\n  \r\n" + padded + "\r\n" + kinect_line(666666, 2) + " ,\n\n";
  const Clip c = parse_kinect_csv(text, "/some/where/crlf take.csv");
  ASSERT_EQ(c.frames(), 3u);
  EXPECT_EQ(at(c, 1, 0, 0), 1.f);
  EXPECT_EQ(at(c, 2, 24, 2), 26.5f);
  EXPECT_EQ(c.name, "crlf take");
  EXPECT_EQ(c.source.path, "/some/where/crlf take.csv");
}

// --- errors ---

TEST(KinectCsvErrors, WrongColumnCount) {
  const std::string good = kinect_line(0, 0);
  const std::string short_line = good.substr(0, good.rfind(','));  // 100 columns
  expect_input_error(lines({good, short_line}), 2, "", "expected 101 columns");
  expect_input_error(lines({good, short_line}), 2, "", "found 100");
  expect_input_error(lines({good + ",7"}), 1, "", "found 102");
  expect_input_error(lines({good + ",,"}), 1, "", "found 102");  // only one trailing comma is allowed
  expect_input_error("1,2,3\n", 1, "", "found 3");
  expect_input_error(std::string(1'000'000, ','), 1, "", "found 1000000");  // one pass, however many commas
}

TEST(KinectCsvErrors, NonNumericValue) {
  const std::string bad = lines({kinect_line(0, 0), with_column(kinect_line(333333, 0), 23, "abc")});
  expect_input_error(bad, 2, "column 23 (ElbowLeft.y)", "'abc' is not a number");
  expect_input_error(with_column(kinect_line(0, 0), 2, ""), 1, "column 2 (SpineBase.x)", "not a number");
  expect_input_error(with_column(kinect_line(0, 0), 4, "1.5x"), 1, "column 4 (SpineBase.z)", "not a number");
}

TEST(KinectCsvErrors, NanAndInfinity) {
  const std::string l = kinect_line(0, 0);
  expect_input_error(with_column(l, 14, "nan"), 1, "column 14 (Head.x)", "not finite");
  expect_input_error(with_column(l, 14, "NaN"), 1, "column 14 (Head.x)", "not finite");
  expect_input_error(with_column(l, 100, "inf"), 1, "column 100 (ThumbRight.z)", "not finite");
  expect_input_error(with_column(l, 100, "-Infinity"), 1, "column 100 (ThumbRight.z)", "not finite");
  expect_input_error(with_column(l, 3, "1e999"), 1, "column 3 (SpineBase.y)", "out of range");
  expect_input_error(with_column(l, 3, "1e300"), 1, "column 3 (SpineBase.y)", "out of range");  // past float
}

TEST(KinectCsvErrors, BadTrackingState) {
  const std::string l = kinect_line(0, 0);
  expect_input_error(with_column(l, 17, "3"), 1, "trackingState of Head", "'3' is not 0");
  expect_input_error(with_column(l, 17, "-1"), 1, "trackingState of Head", "not 0");
  expect_input_error(with_column(l, 5, "2.0"), 1, "trackingState of SpineBase", "not 0");
  expect_input_error(with_column(l, 101, "x"), 1, "trackingState of ThumbRight", "not 0");
}

TEST(KinectCsvErrors, TimestampsMustIncrease) {
  expect_input_error(lines({kinect_line(100, 0), kinect_line(200, 0), kinect_line(150, 0)}), 3, "timestamp",
                     "150 is not after the previous frame's 200");
  expect_input_error(lines({kinect_line(100, 0), kinect_line(100, 0)}), 2, "timestamp", "not after");
  expect_input_error(with_column(kinect_line(0, 0), 1, "12.5"), 1, "timestamp", "not an integer");
  expect_input_error(with_column(kinect_line(0, 0), 1, "99999999999999999999"), 1, "timestamp", "out of range");
}

TEST(KinectCsvErrors, EmptyFileHasNoFrames) {
  expect_input_error("", 0, "", "no frames");
  expect_input_error("\n\r\n  \n", 0, "", "no frames");
}

TEST(KinectCsvErrors, AbsurdTimestampGap) {
  // Filling these would take ~3e7 and ~5e13 frames for 4 rows.
  const std::int64_t p = 333333, far = 9'000'000'000'000'000'000;
  expect_input_error(lines({kinect_line(0, 0), kinect_line(p, 0), kinect_line(2 * p, 0), kinect_line(p * 30'000'000, 0)}),
                     4, "timestamp", "timestamp gap too large");
  // Extreme int64 timestamps: the deltas must not overflow.
  expect_input_error(
      lines({kinect_line(-far, 0), kinect_line(-far + p, 0), kinect_line(-far + 2 * p, 0), kinect_line(far, 0)}), 4,
      "timestamp", "timestamp gap too large");
  // 100 frames per row is the most that filling may add.
  expect_input_error(lines({kinect_line(0, 0), kinect_line(p, 0), kinect_line(2 * p, 0), kinect_line(400 * p, 0)}), 4,
                     "timestamp", "timestamp gap too large");
  EXPECT_EQ(parse_kinect_csv(lines({kinect_line(0, 0), kinect_line(p, 0), kinect_line(2 * p, 0), kinect_line(399 * p, 0)}),
                             "ok.csv")
                .frames(),
            400u);
}

TEST(KinectCsvErrors, LineNumbersCountBlankLines) {
  expect_input_error("\n\r\n" + kinect_line(0, 0) + "\r\n\r\n" + with_column(kinect_line(1, 0), 5, "9") + "\r\n", 5,
                     "trackingState of SpineBase", "not 0");
}

TEST(KinectCsvErrors, ReadNamesThePath) {
  test::TempDir tmp;
  const auto path = tmp.file("bad.csv", kinect_line(0, 0) + "\n" + with_column(kinect_line(1, 0), 23, "?") + "\n");
  try {
    read_kinect_csv(path);
    FAIL() << "accepted bad input";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), path.string());
    EXPECT_EQ(e.line(), 2u);
    EXPECT_EQ(e.field(), "column 23 (ElbowLeft.y)");
  }
  EXPECT_THROW(read_kinect_csv(tmp.path / "missing.csv"), InputError);
}

TEST(KinectCsvErrors, MutatedInputIsParsedOrRejectedNeverCrashes) {
  const std::string base = lines({kinect_line(0, 0), kinect_line(333333, 1), kinect_line(1000000, 2, 1)});
  const std::string alphabet = "0123456789,.-+eE \r\nnaif";
  std::mt19937 rng(1234);
  std::size_t accepted = 0;
  for (int round = 0; round < 3000; ++round) {
    std::string s = base;
    for (int k = 0; k < 1 + round % 4; ++k) {
      const std::size_t pos = rng() % s.size();
      switch (rng() % 3) {
        case 0: s[pos] = alphabet[rng() % alphabet.size()]; break;
        case 1: s.erase(pos, 1 + rng() % 8); break;
        default: s.insert(pos, 1, alphabet[rng() % alphabet.size()]); break;
      }
    }
    try {
      const Clip c = parse_kinect_csv(s, "m.csv");
      EXPECT_EQ(c.positions.size(), c.frames() * 75);
      EXPECT_GE(c.frames(), 1u);
      ++accepted;
    } catch (const InputError&) {
    }
  }
  EXPECT_GT(accepted, 0u);  // some mutations (a digit for a digit) stay valid
}

}  // namespace
}  // namespace chor
