// A corpus: the clips a model trains and validates on, all on one skeleton and
// one frame rate, split into train and validation by whole clips or by long
// contiguous chunks, with per-dimension normalization statistics of the
// training frames. On disk: a folder with corpus.json and clips/*.npy.
#pragma once
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "motion/clip.hpp"

namespace chor {

enum class Split { Train, Validation };
std::string to_string(Split split);

struct CorpusClip {
  Clip clip;
  Split split = Split::Train;
  std::size_t source_begin = 0, source_end = 0;  // frames of the imported clip this part holds
};

// Per-dimension (joint x axis) statistics; models read inputs as (x - mean) / std.
struct Normalization {
  std::vector<float> mean, std;
};

struct SplitOptions {
  double val_fraction = 0.1;
  // "clips": whole clips go to validation; "chunks": the last part of every
  // clip does; "auto": clips when that comes near the fraction, else chunks.
  std::string mode = "auto";
  std::uint64_t seed = 1;
};

struct Corpus {
  std::string skeleton_name;  // "kinect25" or "native"; a couple corpus's "kinect25-couple" or "native-couple"
  Skeleton skeleton;
  double fps = 30;
  std::string split_mode;  // the mode actually used
  double val_fraction = 0;
  std::uint64_t seed = 0;
  std::vector<CorpusClip> clips;
  Normalization normalization;

  std::size_t frames(Split split) const;
  std::size_t clip_count(Split split) const;
};

// Smallest standard deviation kept, so that a joint that never moves along an
// axis does not blow up on normalization (metres).
constexpr float kMinStd = 1e-3f;

// The end of a couple corpus's skeleton name ("kinect25-couple"): its clips
// are couples (couple_clip.hpp), its validation whole takes.
inline constexpr std::string_view kCoupleSuffix = "-couple";

// A chunk split's held-out part is named after its clip with this suffix ("salsa/02#val").
inline constexpr std::string_view kValidationSuffix = "#val";
// The recording a corpus clip comes from: its name less kValidationSuffix.
std::string recording_name(const std::string& clip_name);

// All clips must share skeleton joints and rate (InputError naming the clip
// otherwise). Clips of couples split by whole clips (whole takes) only:
// mode "chunks" is a ParameterError for them, and "auto" means "clips".
Corpus build_corpus(std::vector<Clip> clips, const SplitOptions& options, const std::string& skeleton_name);

Normalization compute_normalization(const Corpus& corpus);
// The same statistics of any frames `dims` values wide: per dimension over
// every frame of every array, in order (what compute_normalization does with
// the training clips).
Normalization normalization_of(std::size_t dims, const std::vector<std::span<const float>>& frames);

// Written atomically: a temporary folder renamed into place.
void save_corpus(const Corpus& corpus, const std::filesystem::path& dir, bool replace);
// Reads and checks a corpus (the folder or its corpus.json).
Corpus load_corpus(const std::filesystem::path& path);

// True if `path` is a corpus folder or a corpus.json.
bool is_corpus(const std::filesystem::path& path);

}  // namespace chor
