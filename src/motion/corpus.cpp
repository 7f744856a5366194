#include "motion/corpus.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "common/atomic_file.hpp"
#include "common/errors.hpp"
#include "common/json_field.hpp"
#include "common/splitmix.hpp"
#include "common/npy.hpp"
#include "motion/clip_store.hpp"
#include "motion/couple_clip.hpp"

namespace chor {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::vector<std::size_t> shuffled_indices(std::size_t n, std::uint64_t seed) {
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::uint64_t state = seed;
  for (std::size_t i = n; i > 1; --i) std::swap(order[i - 1], order[splitmix64(state) % i]);
  return order;
}

std::size_t total_frames(const std::vector<Clip>& clips) {
  std::size_t n = 0;
  for (const Clip& c : clips) n += c.frames();
  return n;
}

// Whole clips to validation, in shuffled order, until the fraction is reached.
// Empty if that cannot come within half to one and a half times the target.
std::vector<bool> choose_validation_clips(const std::vector<Clip>& clips, double target, std::uint64_t seed) {
  std::vector<bool> val(clips.size(), false);
  if (clips.size() < 2) return {};
  std::size_t frames = 0;
  for (std::size_t i : shuffled_indices(clips.size(), seed)) {
    if (frames >= target) break;
    if (frames + clips[i].frames() > 1.5 * target) continue;
    val[i] = true;
    frames += clips[i].frames();
  }
  if (frames < 0.5 * target || std::all_of(val.begin(), val.end(), [](bool v) { return v; })) return {};
  return val;
}

void split_by_clips(Corpus& corpus, std::vector<Clip>& clips, const std::vector<bool>& val) {
  for (std::size_t i = 0; i < clips.size(); ++i) {
    const std::size_t n = clips[i].frames();
    corpus.clips.push_back({std::move(clips[i]), val[i] ? Split::Validation : Split::Train, 0, n});
  }
}

// The last `fraction` of every clip goes to validation: contiguous, never overlapping training frames.
void split_by_chunks(Corpus& corpus, std::vector<Clip>& clips, double fraction) {
  for (Clip& c : clips) {
    const std::size_t n = c.frames();
    const std::size_t val = static_cast<std::size_t>(std::llround(fraction * static_cast<double>(n)));
    const std::size_t cut = n - std::min(val, n);
    if (cut > 0) {
      Clip train = slice_frames(c, 0, cut);
      corpus.clips.push_back({std::move(train), Split::Train, 0, cut});
    }
    if (cut < n) {
      Clip v = slice_frames(c, cut, n);
      v.name += kValidationSuffix;
      corpus.clips.push_back({std::move(v), Split::Validation, cut, n});
    }
  }
}

std::string file_stem_for(std::size_t index, const std::string& name) {
  std::string safe;
  for (char ch : name) safe += std::isalnum(static_cast<unsigned char>(ch)) || ch == '-' || ch == '_' ? ch : '-';
  return fmt::format("{:04d}-{}", index, safe);
}

Split parse_split(const std::string& s, const std::string& file, const std::string& where) {
  if (s == "train") return Split::Train;
  if (s == "validation") return Split::Validation;
  throw InputError(file, 0, where, fmt::format("split '{}' is not train or validation", s));
}

CorpusClip load_corpus_clip(const json& entry, const Corpus& corpus, const fs::path& dir, std::size_t index) {
  const std::string file = (dir / "corpus.json").string();
  const std::string where = fmt::format("clips[{}]", index);
  if (!entry.is_object()) throw InputError(file, 0, where, "must be an object");
  CorpusClip cc;
  cc.clip.name = json_field<std::string>(entry, "name", file);
  cc.clip.skeleton = corpus.skeleton;
  cc.clip.fps = corpus.fps;
  cc.split = parse_split(json_field<std::string>(entry, "split", file), file, where);
  const auto range = json_field<std::vector<std::size_t>>(entry, "source_frames", file);
  if (range.size() != 2 || range[0] > range[1]) throw InputError(file, 0, where + ".source_frames", "must be [begin, end]");
  cc.source_begin = range[0];
  cc.source_end = range[1];
  cc.clip.source = source_from_json(entry.value("source", json(nullptr)), file);
  const fs::path npy = dir / json_field<std::string>(entry, "positions", file);
  auto a = load_npy_f32(npy);
  if (a.shape.size() != 3 || a.shape[1] != corpus.skeleton.size() || a.shape[2] != 3)
    throw InputError(npy.string(), 0, "shape", fmt::format("expected (frames, {}, 3)", corpus.skeleton.size()));
  if (a.shape[0] != range[1] - range[0])
    throw InputError(npy.string(), 0, "shape", fmt::format("has {} frames, corpus.json says {}", a.shape[0], range[1] - range[0]));
  cc.clip.positions = std::move(a.data);
  check_finite(cc.clip, npy.string());
  if (entry.contains("confidence") && !entry["confidence"].is_null()) {
    const fs::path conf = dir / json_field<std::string>(entry, "confidence", file);
    auto c = load_npy_u8(conf);
    if (c.shape != std::vector<std::size_t>{cc.clip.frames(), cc.clip.joints()})
      throw InputError(conf.string(), 0, "shape", "does not match the positions");
    cc.clip.confidence = std::move(c.data);
  }
  return cc;
}

}  // namespace

std::string recording_name(const std::string& clip_name) {
  return clip_name.ends_with(kValidationSuffix) ? clip_name.substr(0, clip_name.size() - kValidationSuffix.size())
                                                : clip_name;
}

std::string to_string(Split split) { return split == Split::Train ? "train" : "validation"; }

std::size_t Corpus::frames(Split split) const {
  std::size_t n = 0;
  for (const CorpusClip& c : clips)
    if (c.split == split) n += c.clip.frames();
  return n;
}

std::size_t Corpus::clip_count(Split split) const {
  return static_cast<std::size_t>(std::count_if(clips.begin(), clips.end(), [&](const CorpusClip& c) { return c.split == split; }));
}

Normalization compute_normalization(const Corpus& corpus) {
  // Statistics of the training frames only: validation stays unseen.
  std::vector<std::span<const float>> train;
  for (const CorpusClip& c : corpus.clips)
    if (c.split == Split::Train) train.push_back(c.clip.positions);
  return normalization_of(corpus.skeleton.size() * 3, train);
}

Normalization normalization_of(std::size_t dims, const std::vector<std::span<const float>>& frames) {
  std::vector<double> sum(dims, 0), sum_sq(dims, 0);
  std::size_t n = 0;
  for (std::span<const float> clip : frames) {
    for (std::size_t t = 0; t + dims <= clip.size(); t += dims, ++n) {
      const float* f = clip.data() + t;
      for (std::size_t d = 0; d < dims; ++d) {
        sum[d] += f[d];
        sum_sq[d] += static_cast<double>(f[d]) * f[d];
      }
    }
  }
  Normalization norm{std::vector<float>(dims, 0.f), std::vector<float>(dims, 1.f)};
  if (n == 0) return norm;
  for (std::size_t d = 0; d < dims; ++d) {
    const double mean = sum[d] / static_cast<double>(n);
    const double var = std::max(0.0, sum_sq[d] / static_cast<double>(n) - mean * mean);
    norm.mean[d] = static_cast<float>(mean);
    norm.std[d] = std::max(kMinStd, static_cast<float>(std::sqrt(var)));
  }
  return norm;
}

Corpus build_corpus(std::vector<Clip> clips, const SplitOptions& options, const std::string& skeleton_name) {
  if (clips.empty()) throw ParameterError("no clips to build a corpus from");
  if (!(options.val_fraction >= 0 && options.val_fraction < 1))
    throw ParameterError(fmt::format("--val-fraction {} must be at least 0 and below 1", options.val_fraction));
  if (options.mode != "auto" && options.mode != "clips" && options.mode != "chunks")
    throw ParameterError(fmt::format("--split '{}' is not auto, clips or chunks", options.mode));
  // A couple is one take: its tail in validation would leave the take in both splits.
  if (options.mode == "chunks" && is_couple(clips[0].skeleton))
    throw ParameterError("--split chunks: a couple corpus holds out whole takes, so that no take is in both "
                         "training and validation; give --split clips (the default for couples)");
  Corpus corpus;
  corpus.skeleton_name = skeleton_name;
  corpus.skeleton = clips[0].skeleton;
  corpus.fps = clips[0].fps;
  corpus.val_fraction = options.val_fraction;
  corpus.seed = options.seed;
  for (const Clip& c : clips) {
    const std::string who = c.source.path.empty() ? c.name : c.source.path;
    if (!c.skeleton.same_joints(corpus.skeleton))
      throw InputError(who, 0, "skeleton", fmt::format("differs from the first clip's ({} joints vs {}); "
                                                       "import with --skeleton kinect25 to put all on one skeleton",
                                                       c.joints(), corpus.skeleton.size()));
    if (std::abs(c.fps - corpus.fps) > 1e-6 * corpus.fps)
      throw InputError(who, 0, "fps", fmt::format("{} differs from the first clip's {}; give --fps", c.fps, corpus.fps));
    if (corpus.skeleton.rest_offsets.empty()) corpus.skeleton.rest_offsets = c.skeleton.rest_offsets;
  }
  const double target = options.val_fraction * static_cast<double>(total_frames(clips));
  std::vector<bool> val;
  if (options.val_fraction > 0 && options.mode != "chunks") val = choose_validation_clips(clips, target, options.seed);
  if (options.val_fraction == 0) val.assign(clips.size(), false);
  if (!val.empty()) {
    corpus.split_mode = options.val_fraction == 0 ? "none" : "clips";
    split_by_clips(corpus, clips, val);
  } else if (is_couple(corpus.skeleton)) {
    throw ParameterError(fmt::format("a couple corpus holds out whole takes, and no set of them comes near {:.0f} "
                                     "validation frames ({:g} of {} frames); give another --val-fraction (0: none)",
                                     target, options.val_fraction, total_frames(clips)));
  } else if (options.mode == "clips") {
    throw ParameterError(fmt::format("--split clips: no set of whole clips comes near {:.0f} validation frames; "
                                     "use --split chunks or another --val-fraction", target));
  } else {
    corpus.split_mode = "chunks";
    split_by_chunks(corpus, clips, options.val_fraction);
  }
  corpus.normalization = compute_normalization(corpus);
  return corpus;
}

void save_corpus(const Corpus& corpus, const fs::path& dir, bool replace) {
  build_directory_atomic(dir, replace, [&](const fs::path& tmp) {
    fs::create_directories(tmp / "clips");
    json clips = json::array();
    for (std::size_t i = 0; i < corpus.clips.size(); ++i) {
      const CorpusClip& cc = corpus.clips[i];
      const std::string stem = "clips/" + file_stem_for(i, cc.clip.name);
      const std::vector<std::size_t> shape = {cc.clip.frames(), cc.clip.joints(), 3};
      write_file_atomic(tmp / (stem + ".npy"), encode_npy(shape, cc.clip.positions.data()));
      json entry = {{"name", cc.clip.name},
                    {"split", to_string(cc.split)},
                    {"frames", cc.clip.frames()},
                    {"positions", stem + ".npy"},
                    {"source", source_to_json(cc.clip.source)},
                    {"source_frames", {cc.source_begin, cc.source_end}}};
      entry["confidence"] = nullptr;
      if (!cc.clip.confidence.empty()) {
        write_file_atomic(tmp / (stem + ".confidence.npy"),
                          encode_npy({cc.clip.frames(), cc.clip.joints()}, cc.clip.confidence.data()));
        entry["confidence"] = stem + ".confidence.npy";
      }
      clips.push_back(std::move(entry));
    }
    json skeleton = skeleton_to_json(corpus.skeleton);
    skeleton["name"] = corpus.skeleton_name;
    const json j = {{"format", "chor.corpus"},
                    {"version", 1},
                    {"fps", corpus.fps},
                    {"units", "m"},
                    {"up", "y"},
                    {"skeleton", skeleton},
                    {"split", {{"mode", corpus.split_mode}, {"val_fraction", corpus.val_fraction}, {"seed", corpus.seed}}},
                    {"normalization", {{"mean", corpus.normalization.mean}, {"std", corpus.normalization.std},
                                       {"over", "training frames"}, {"min_std", kMinStd}}},
                    {"clips", clips}};
    write_file_atomic(tmp / "corpus.json", j.dump(1) + "\n");
  });
}

bool is_corpus(const fs::path& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) return fs::exists(path / "corpus.json", ec);
  return path.filename() == "corpus.json";
}

Corpus load_corpus(const fs::path& path) {
  if (!fs::exists(path)) throw InputError(path.string(), 0, "", "no such corpus folder");
  const fs::path dir = fs::is_directory(path) ? path : path.parent_path();
  const std::string file = (dir / "corpus.json").string();
  if (!fs::exists(dir / "corpus.json")) throw InputError(file, 0, "", "not a chor corpus (no corpus.json)");
  const json j = read_json_file(dir / "corpus.json");
  if (json_field<std::string>(j, "format", file) != "chor.corpus") throw InputError(file, 0, "format", "is not 'chor.corpus'");
  if (json_field<int>(j, "version", file) != 1) throw InputError(file, 0, "version", "unsupported corpus version");
  Corpus corpus;
  corpus.fps = json_field<double>(j, "fps", file);
  if (!(corpus.fps > 0) || !std::isfinite(corpus.fps)) throw InputError(file, 0, "fps", "must be positive");
  const json sk = json_field<json>(j, "skeleton", file);
  corpus.skeleton = skeleton_from_json(sk, file);
  corpus.skeleton_name = sk.value("name", "native");
  if (corpus.skeleton_name.ends_with(kCoupleSuffix) && !is_couple(corpus.skeleton))
    throw InputError(file, 0, "skeleton.name",
                     fmt::format("'{}' says a couple, but the joints are not two bodies named A: and B:",
                                 corpus.skeleton_name));
  const json split = json_field<json>(j, "split", file);
  corpus.split_mode = json_field<std::string>(split, "mode", file);
  corpus.val_fraction = json_field<double>(split, "val_fraction", file);
  corpus.seed = json_field<std::uint64_t>(split, "seed", file);
  const json norm = json_field<json>(j, "normalization", file);
  corpus.normalization.mean = json_field<std::vector<float>>(norm, "mean", file);
  corpus.normalization.std = json_field<std::vector<float>>(norm, "std", file);
  const std::size_t dims = corpus.skeleton.size() * 3;
  if (corpus.normalization.mean.size() != dims || corpus.normalization.std.size() != dims)
    throw InputError(file, 0, "normalization", fmt::format("needs {} values per statistic", dims));
  for (std::size_t d = 0; d < dims; ++d)
    if (!std::isfinite(corpus.normalization.mean[d]) || !(corpus.normalization.std[d] > 0) ||
        !std::isfinite(corpus.normalization.std[d]))
      throw InputError(file, 0, fmt::format("normalization[{}]", d), "mean must be finite and std positive");
  const json clips = json_field<json>(j, "clips", file);
  if (!clips.is_array()) throw InputError(file, 0, "clips", "must be a list");
  for (std::size_t i = 0; i < clips.size(); ++i) corpus.clips.push_back(load_corpus_clip(clips[i], corpus, dir, i));
  return corpus;
}

}  // namespace chor
