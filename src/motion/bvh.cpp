#include "motion/bvh.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <numbers>
#include <string_view>

#include <fmt/format.h>

#include "common/atomic_file.hpp"
#include "common/errors.hpp"
#include "motion/rotation.hpp"

namespace chor {

namespace {

// Limits that keep hostile files from exhausting memory before they fail.
constexpr std::size_t kMaxJoints = 10000;
constexpr std::size_t kMaxChannelsPerJoint = 6;

constexpr std::array<std::string_view, 6> kChannelNames = {"Xposition", "Yposition", "Zposition",
                                                           "Xrotation", "Yrotation", "Zrotation"};

// Splits the text into whitespace-separated words, remembering line numbers.
// LF, CRLF and lone CR all end a line.
class Tokenizer {
 public:
  Tokenizer(const std::string& text, const std::string& name) : text_(text), name_(name) {}

  bool at_end() {
    skip_space();
    return pos_ >= text_.size();
  }
  // The line of the last word read: where an error is, or where the file ended.
  std::size_t line() const { return token_line_; }
  const std::string& name() const { return name_; }

  // The next word; an error naming `what` if the file ends first.
  std::string_view next(const char* what) {
    if (at_end()) fail("", fmt::format("file ends where {} was expected (truncated?)", what));
    const std::size_t start = pos_;
    token_line_ = line_;
    while (pos_ < text_.size() && !is_space(text_[pos_])) ++pos_;
    return std::string_view(text_).substr(start, pos_ - start);
  }

  void expect(std::string_view word) {
    const std::string_view got = next(fmt::format("'{}'", word).c_str());
    if (got != word) fail("", fmt::format("expected '{}', found '{}'", word, got));
  }

  double number(const std::string& field) {
    return to_number(next(field.c_str()), [&] { return field; });
  }

  // A finite number, or an error naming field() (called only on failure, so
  // that the frame lines' millions of values cost no formatting).
  template <typename Field>
  double to_number(std::string_view w, const Field& field) const {
    if (w.size() > 1 && w[0] == '+') w.remove_prefix(1);  // from_chars rejects a leading '+'
    double v = 0;
    const auto [end, ec] = std::from_chars(w.data(), w.data() + w.size(), v);
    if (ec != std::errc() || end != w.data() + w.size()) fail(field(), fmt::format("'{}' is not a number", w));
    if (!std::isfinite(v)) fail(field(), fmt::format("'{}' is not finite", w));
    return v;
  }

  std::size_t count(const std::string& field, std::size_t max) {
    const std::string_view w = next(field.c_str());
    std::size_t v = 0;
    const auto [end, ec] = std::from_chars(w.data(), w.data() + w.size(), v);
    if (ec != std::errc() || end != w.data() + w.size())
      fail(field, fmt::format("'{}' is not a whole number", w));
    if (v > max) fail(field, fmt::format("{} is more than the {} allowed", v, max));
    return v;
  }

  // A joint's name: the rest of its line, so that "Bip01 L Thigh" is one name (as Blender reads it).
  std::string_view joint_name() {
    if (at_end()) fail("", "file ends where a joint name was expected (truncated?)");
    std::string_view n = rest_of_line();
    while (!n.empty() && is_space(n.back())) n.remove_suffix(1);
    return n;
  }

  // Words of the current line from the current position (motion data are line-based).
  std::string_view rest_of_line() {
    while (pos_ < text_.size() && (text_[pos_] == ' ' || text_[pos_] == '\t')) ++pos_;
    const std::size_t start = pos_;
    token_line_ = line_;
    while (pos_ < text_.size() && text_[pos_] != '\n' && text_[pos_] != '\r') ++pos_;
    return std::string_view(text_).substr(start, pos_ - start);
  }

  [[noreturn]] void fail(const std::string& field, const std::string& what) const {
    throw InputError(name_, token_line_, field, what);
  }

 private:
  static bool is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v'; }

  void skip_space() {
    while (pos_ < text_.size() && is_space(text_[pos_])) {
      // CRLF counts once: the CR ends the line, the LF after it does not.
      if (text_[pos_] == '\n' && !(pos_ > 0 && text_[pos_ - 1] == '\r')) ++line_;
      if (text_[pos_] == '\r') ++line_;
      ++pos_;
    }
  }

  const std::string& text_;
  const std::string& name_;
  std::size_t pos_ = 0;
  std::size_t line_ = 1;
  std::size_t token_line_ = 1;
};

BvhChannel parse_channel(Tokenizer& tok, const std::string& joint) {
  const std::string field = fmt::format("CHANNELS of {}", joint);
  const std::string_view w = tok.next(field.c_str());
  for (std::size_t i = 0; i < kChannelNames.size(); ++i)
    if (w == kChannelNames[i]) return static_cast<BvhChannel>(i);
  tok.fail(field, fmt::format("unknown channel '{}' (expected X/Y/Z position or rotation)", w));
}

void parse_channels(Tokenizer& tok, BvhFile& bvh, BvhJoint& joint) {
  const std::size_t n = tok.count(fmt::format("CHANNELS count of {}", joint.name), kMaxChannelsPerJoint);
  joint.first_channel = bvh.channel_count;
  for (std::size_t i = 0; i < n; ++i) {
    const BvhChannel c = parse_channel(tok, joint.name);
    for (BvhChannel seen : joint.channels)
      if (seen == c)
        tok.fail(fmt::format("CHANNELS of {}", joint.name),
                 fmt::format("channel {} listed twice", kChannelNames[static_cast<int>(c)]));
    joint.channels.push_back(c);
  }
  bvh.channel_count += n;
}

void parse_offset(Tokenizer& tok, BvhJoint& joint) {
  tok.expect("OFFSET");
  for (int k = 0; k < 3; ++k) joint.offset[k] = tok.number(fmt::format("OFFSET of {}", joint.name));
}

// One joint's body after its '{': OFFSET, CHANNELS, then children until '}'.
// Iterative (an explicit stack), so deep nesting cannot overflow the call stack.
void parse_hierarchy(Tokenizer& tok, BvhFile& bvh) {
  tok.expect("HIERARCHY");
  tok.expect("ROOT");
  std::vector<int> open;  // joints whose '}' has not been seen yet
  auto begin_joint = [&](std::string name, bool end_site) {
    if (bvh.joints.size() >= kMaxJoints) tok.fail("", fmt::format("more than {} joints", kMaxJoints));
    BvhJoint j;
    j.parent = open.empty() ? -1 : open.back();
    j.name = std::move(name);
    j.end_site = end_site;
    tok.expect("{");
    parse_offset(tok, j);
    if (!end_site) {
      tok.expect("CHANNELS");
      parse_channels(tok, bvh, j);
    }
    bvh.joints.push_back(std::move(j));
    open.push_back(static_cast<int>(bvh.joints.size()) - 1);
  };
  begin_joint(std::string(tok.joint_name()), false);
  while (!open.empty()) {
    const std::string_view w = tok.next("'}' or a child joint");
    const bool in_end_site = bvh.joints[open.back()].end_site;
    if (w == "}") {
      open.pop_back();
    } else if (w == "JOINT" && !in_end_site) {
      begin_joint(std::string(tok.joint_name()), false);
    } else if (w == "End" && !in_end_site) {
      tok.expect("Site");
      begin_joint(bvh.joints[open.back()].name + "_End", true);
    } else if (w == "ROOT") {
      tok.fail("ROOT", "files with several ROOT skeletons are not supported");
    } else {
      tok.fail("", fmt::format("expected 'JOINT', 'End Site' or '}}' inside {}, found '{}'",
                               bvh.joints[open.back()].name, w));
    }
  }
  if (bvh.channel_count == 0) tok.fail("CHANNELS", "the skeleton has no channels");
}

void parse_motion_header(Tokenizer& tok, BvhFile& bvh) {
  tok.expect("MOTION");
  tok.expect("Frames:");
  bvh.frames = tok.count("Frames", std::size_t{1} << 40);
  tok.expect("Frame");
  tok.expect("Time:");
  bvh.frame_time = tok.number("Frame Time");
  if (!(bvh.frame_time > 0)) tok.fail("Frame Time", "must be positive");
}

// One frame line: exactly channel_count finite numbers.
void parse_frame_line(Tokenizer& tok, const BvhFile& bvh, std::size_t frame, std::string_view line,
                      std::vector<double>& out) {
  std::size_t count = 0;
  const char* p = line.data();
  const char* end = line.data() + line.size();
  while (true) {
    while (p < end && (*p == ' ' || *p == '\t')) ++p;
    if (p == end) break;
    const char* word_end = p;
    while (word_end < end && *word_end != ' ' && *word_end != '\t') ++word_end;
    ++count;
    if (count <= bvh.channel_count)
      out.push_back(tok.to_number(std::string_view(p, word_end - p),
                                  [&] { return fmt::format("frame {} value {}", frame + 1, count); }));
    p = word_end;
  }
  if (count != bvh.channel_count)
    tok.fail(fmt::format("frame {}", frame + 1),
             fmt::format("has {} values, the hierarchy declares {} channels", count, bvh.channel_count));
}

void parse_motion(Tokenizer& tok, const std::string& text, BvhFile& bvh) {
  // Reserve no more than the text could hold, whatever the header claims.
  bvh.motion.reserve(std::min(bvh.frames * bvh.channel_count, text.size() / 2));
  std::size_t frame = 0;
  while (!tok.at_end()) {
    const std::string_view line = tok.rest_of_line();
    if (frame == bvh.frames)
      tok.fail("Frames", fmt::format("the header says {} frames but more lines follow", bvh.frames));
    parse_frame_line(tok, bvh, frame, line, bvh.motion);
    ++frame;
  }
  if (frame < bvh.frames)
    tok.fail("Frames", fmt::format("the header says {} frames, the file has {} (truncated?)", bvh.frames, frame));
}

bool has_position_channel(const BvhJoint& j) {
  return std::any_of(j.channels.begin(), j.channels.end(), [](BvhChannel c) { return c <= BvhChannel::Zposition; });
}

// A joint's local transform from its channel values: rotations compose in the
// order the file lists them (R = R1 R2 R3). A joint with position channels is
// where they put it, and its OFFSET is its rest pose only (an axis without a
// channel is 0), as Blender's importer reads it: Mixamo's root has the hip
// height in both, and adding them floated its dancers a hip height up.
void local_transform(const BvhJoint& j, const double* values, Vec3& translation, Mat3& rotation) {
  translation = has_position_channel(j) ? Vec3{0, 0, 0} : j.offset;
  rotation = kIdentity3;
  for (std::size_t k = 0; k < j.channels.size(); ++k) {
    const BvhChannel c = j.channels[k];
    const double v = values[j.first_channel + k];
    if (c <= BvhChannel::Zposition) translation[static_cast<int>(c)] = v;
    else rotation = multiply(rotation, axis_rotation(static_cast<int>(c) - static_cast<int>(BvhChannel::Xrotation),
                                                       v * std::numbers::pi / 180.0));
  }
}

}  // namespace

BvhFile parse_bvh(const std::string& text, const std::string& name) {
  Tokenizer tok(text, name);
  if (tok.at_end()) throw InputError(name, 0, "", "empty file");
  BvhFile bvh;
  parse_hierarchy(tok, bvh);
  parse_motion_header(tok, bvh);
  parse_motion(tok, text, bvh);
  return bvh;
}

Clip bvh_to_clip(const BvhFile& bvh, const BvhOptions& options, const std::string& name) {
  const double fps = options.fps_override > 0 ? options.fps_override : 1.0 / bvh.frame_time;
  if (!std::isfinite(fps) || fps <= 0 || fps > 100000)
    throw InputError(name, 0, "Frame Time", fmt::format("gives an impossible frame rate {}", fps));
  Clip clip;
  clip.name = std::filesystem::path(name).stem().string();
  clip.fps = fps;
  clip.source = {name, "bvh", fps, 1.0 / bvh.frame_time};
  const std::size_t n = bvh.joints.size();
  for (const BvhJoint& j : bvh.joints) {
    clip.skeleton.names.push_back(j.name);
    clip.skeleton.parents.push_back(j.parent);
    const Vec3& o = j.offset;
    clip.skeleton.rest_offsets.push_back({o[0] * options.metres_per_unit, o[1] * options.metres_per_unit,
                                          o[2] * options.metres_per_unit});
  }
  clip.positions.resize(bvh.frames * n * 3);
  std::vector<Vec3> world_pos(n);
  std::vector<Mat3> world_rot(n);
  for (std::size_t t = 0; t < bvh.frames; ++t) {
    const double* values = bvh.motion.data() + t * bvh.channel_count;
    float* out = clip.frame(t);
    for (std::size_t j = 0; j < n; ++j) {
      Vec3 translation;
      Mat3 rotation;
      local_transform(bvh.joints[j], values, translation, rotation);
      const int p = bvh.joints[j].parent;
      if (p < 0) {
        world_pos[j] = translation;
        world_rot[j] = rotation;
      } else {
        const Vec3 d = rotate(world_rot[p], translation);
        world_pos[j] = {world_pos[p][0] + d[0], world_pos[p][1] + d[1], world_pos[p][2] + d[2]};
        world_rot[j] = multiply(world_rot[p], rotation);
      }
      for (int k = 0; k < 3; ++k) out[j * 3 + k] = static_cast<float>(world_pos[j][k] * options.metres_per_unit);
    }
  }
  return clip;
}

Clip read_bvh(const std::filesystem::path& path, const BvhOptions& options) {
  const std::string name = path.string();
  return bvh_to_clip(parse_bvh(read_file(path), name), options, name);
}

double metres_per_unit(const std::string& unit) {
  if (unit == "m") return 1.0;
  if (unit == "cm") return 0.01;
  if (unit == "mm") return 0.001;
  if (unit == "in") return 0.0254;
  if (unit == "ft") return 0.3048;
  throw ParameterError(fmt::format("unknown length unit '{}' (use m, cm, mm, in or ft)", unit));
}

}  // namespace chor
