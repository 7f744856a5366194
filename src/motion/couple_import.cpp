#include "motion/couple_import.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <map>
#include <tuple>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include "common/errors.hpp"
#include "common/json_field.hpp"
#include "motion/clip_store.hpp"
#include "motion/couple_clip.hpp"
#include "motion/floor.hpp"

namespace chor {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// ---------------------------------------------------------------- pairing by number

// The number a file's stem is ("01" -> 1), or -1 when it is not one.
long stem_number(const fs::path& file) {
  const std::string stem = file.stem().string();
  const auto digit = [](char c) { return c >= '0' && c <= '9'; };
  if (stem.empty() || stem.size() > 9 || !std::all_of(stem.begin(), stem.end(), digit)) return -1;
  long n = 0;
  std::from_chars(stem.data(), stem.data() + stem.size(), n);
  return n;
}

// Where a numbered file sits: its folder, its number, its extension (a
// partner shares folder and extension). Ordered folder first, then number.
using NumberKey = std::tuple<std::string, long, std::string>;

NumberKey key_of(const fs::path& file, long number) {
  return {file.parent_path().lexically_normal().string(), number, file.extension().string()};
}

// ---------------------------------------------------------------- pair maps

// Pair `i`'s file `k` from the map: resolved against the map's folder, and there.
fs::path pair_map_file(const json& name, const fs::path& map_file, std::size_t i, std::size_t k) {
  const std::string field = fmt::format("pairs[{}][{}]", i, k);
  if (!name.is_string() || name.get<std::string>().empty())
    throw InputError(map_file.string(), 0, field, fmt::format("must be a file name, not {}", name.dump()));
  fs::path p = name.get<std::string>();
  if (p.is_relative()) p = map_file.parent_path() / p;
  p = p.lexically_normal();
  std::error_code ec;
  if (!fs::is_regular_file(p, ec))
    throw InputError(map_file.string(), 0, field,
                     fmt::format("'{}': no such file ({} is relative to the map's folder)", p.string(),
                                 name.get<std::string>()));
  return p;
}

// ---------------------------------------------------------------- alignment

void check_one_dancer(const Clip& clip, const fs::path& file) {
  if (clip.skeleton.dancers() != 1)
    throw InputError(file.string(), 0, "skeleton",
                     fmt::format("holds {} dancers; each file of a couple is one dancer", clip.skeleton.dancers()));
}

}  // namespace

std::vector<CouplePaths> pair_by_number(const std::vector<fs::path>& files, int offset) {
  if (offset < 1) throw ParameterError(fmt::format("--couple-offset {} must be at least 1", offset));
  std::vector<fs::path> unpaired;
  std::map<NumberKey, fs::path> numbered;
  for (const fs::path& f : files) {
    const long n = stem_number(f);
    if (n < 0) {
      unpaired.push_back(f);
      continue;
    }
    const auto [it, fresh] = numbered.emplace(key_of(f, n), f);
    if (!fresh)
      throw InputError(f.string(), 0, "couples",
                       fmt::format("is numbered {} as {} is: pairing by number needs one file a number", n,
                                   it->second.string()));
  }
  std::vector<CouplePaths> pairs;
  std::map<NumberKey, bool> taken;
  for (const auto& [key, file] : numbered) {
    if (taken[key]) continue;  // some file's B already
    NumberKey partner = key;
    std::get<1>(partner) += offset;
    const auto found = numbered.find(partner);
    if (found == numbered.end() || taken[partner]) {
      unpaired.push_back(file);
      continue;
    }
    taken[key] = taken[partner] = true;
    pairs.push_back({file, found->second});
  }
  if (!unpaired.empty()) {
    std::sort(unpaired.begin(), unpaired.end());
    std::vector<std::string> names;
    for (const fs::path& f : unpaired) names.push_back(f.string());
    throw InputError(unpaired.front().string(), 0, "couples",
                     fmt::format("{} file(s) have no partner (file N pairs with N+{} in the same folder): {}; "
                                 "give --pair-map FILE.json to name the pairs",
                                 unpaired.size(), offset, fmt::join(names, ", ")));
  }
  return pairs;
}

std::vector<CouplePaths> read_pair_map(const fs::path& map_file) {
  const std::string file = map_file.string();
  const json j = read_json_file(map_file);
  if (!j.is_object()) throw InputError(file, 0, "", "a pair map is {\"pairs\": [[\"A.bvh\", \"B.bvh\"], ...]}");
  const json pairs = json_field<json>(j, "pairs", file);
  if (!pairs.is_array() || pairs.empty())
    throw InputError(file, 0, "pairs", "must be a non-empty list of [A, B] file pairs");
  std::vector<CouplePaths> out;
  std::map<fs::path, std::string> seen;  // each file's place in the map, by its canonical path
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    const json& pair = pairs[i];
    if (!pair.is_array() || pair.size() != 2)
      throw InputError(file, 0, fmt::format("pairs[{}]", i), fmt::format("must be [A, B], not {}", pair.dump()));
    fs::path ends[2];
    for (std::size_t k = 0; k < 2; ++k) {
      ends[k] = pair_map_file(pair[k], map_file, i, k);
      const std::string field = fmt::format("pairs[{}][{}]", i, k);
      const auto [it, fresh] = seen.emplace(fs::weakly_canonical(ends[k]), field);
      if (!fresh)
        throw InputError(file, 0, field,
                         fmt::format("'{}' is {} already: a dancer is in one take", ends[k].string(), it->second));
    }
    out.push_back({ends[0], ends[1]});
  }
  return out;
}

std::size_t couple_frame_tolerance(std::size_t frames_a, std::size_t frames_b) {
  const double one_percent = 0.01 * static_cast<double>(std::max(frames_a, frames_b));
  return std::max<std::size_t>(2, static_cast<std::size_t>(std::floor(one_percent)));
}

Clip couple_of(Clip a, Clip b, const fs::path& file_a, const fs::path& file_b, const std::string& name) {
  const std::string fa = file_a.string(), fb = file_b.string();
  check_one_dancer(a, file_a);
  check_one_dancer(b, file_b);
  if (std::abs(a.fps - b.fps) > 1e-6 * std::max(a.fps, b.fps))
    throw InputError(fa, 0, "couple",
                     fmt::format("{} ({:g} fps) and {} ({:g} fps) differ in rate: the partners of a take are "
                                 "imported at one rate (--fps N; --fps-in for a header that is wrong)",
                                 fa, a.fps, fb, b.fps));
  if (!a.skeleton.same_joints(b.skeleton))
    throw InputError(fa, 0, "couple",
                     fmt::format("{} ({} joints) and {} ({} joints) are on different skeletons: import both onto "
                                 "one (--skeleton kinect25)",
                                 fa, a.joints(), fb, b.joints()));
  const std::size_t na = a.frames(), nb = b.frames(), tolerance = couple_frame_tolerance(na, nb);
  const std::size_t gap = na > nb ? na - nb : nb - na;
  if (gap > tolerance)
    throw InputError(fa, 0, "couple",
                     fmt::format("{} ({} frames) and {} ({} frames, at {:g} fps) cannot be aligned: they differ by {} "
                                 "frames ({:.2f} s), more than the {} that partners of one take may (2 frames or 1 %); "
                                 "are they one take, each read at its true rate (--fps-in)?",
                                 fa, na, fb, nb, a.fps, gap, static_cast<double>(gap) / a.fps, tolerance));
  // Both start together: the overlap is the shorter's frames.
  const std::size_t frames = std::min(na, nb);
  if (na != frames) a = slice_frames(a, 0, frames);
  if (nb != frames) b = slice_frames(b, 0, frames);
  Clip couple = join_dancers(a, b, name);
  couple.source.partner_path = b.source.path.empty() ? fb : b.source.path;
  return couple;
}

Clip import_couple(const CouplePaths& files, const ImportOptions& options, const std::string& name,
                   CoupleReport* report) {
  CoupleReport local;
  CoupleReport& r = report ? *report : local;
  // Read at their own heights, then stood on one floor: the partners of a take share it.
  ImportOptions own_heights = options;
  own_heights.keep_height = true;
  Clip a = read_motion_file(files.a, own_heights), b = read_motion_file(files.b, own_heights);
  if (!options.keep_height && !is_chor_clip_file(files.a) && !is_chor_clip_file(files.b)) stand_on_floor({&a, &b});
  a = import_read_clip(std::move(a), files.a, options, &r.maps[0]);
  b = import_read_clip(std::move(b), files.b, options, &r.maps[1]);
  r.frames = {a.frames(), b.frames()};
  return couple_of(std::move(a), std::move(b), files.a, files.b, name);
}

}  // namespace chor
