// Kinect v2 skeleton CSV, the paper's sensor: one line per frame,
//   timestamp (100 ns ticks), then x, y, z (metres, camera space), trackingState
//   for each of the 25 joints in SDK JointType order.
// Dropped frames are filled by resampling on the timestamps, so the clip has a
// uniform rate; filled frames are marked Inferred at best.
// LF or CRLF; blank lines are skipped; one trailing comma per line is allowed
// (the Labanotation Suite's recorder writes one). The rate is measured from the
// timestamps (1 frame: 30 fps); see measure_period in the .cpp for why it is
// not simply the median delta.
#pragma once
#include <filesystem>
#include <string>

#include "motion/clip.hpp"

namespace chor {

// `name` is the file name used in errors ("NAME:LINE: field: ...") and as
// the clip's source path; the clip is named after its stem.
// Throws InputError on any malformed line, naming its 1-based line and column.
Clip parse_kinect_csv(const std::string& text, const std::string& name);
Clip read_kinect_csv(const std::filesystem::path& path);

// Writing, as the reader reads it: frame k at round(k * 1e7 / fps) ticks;
// each joint's state from the clip's confidence, Tracked when it has none.
// Throws ParameterError unless the clip is on Kinect25's joints.
std::string format_kinect_csv(const Clip& clip);
void write_kinect_csv(const Clip& clip, const std::filesystem::path& path);  // atomically

}  // namespace chor
