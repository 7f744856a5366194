// From a corpus to the model's batches: clips normalized with the corpus
// statistics, random training windows, and a fixed set of validation windows.
// A window is T+1 consecutive frames: the model reads frames 0..T-1 and
// predicts 1..T. Batches are time-major: [T+1, B, c].
#pragma once
#include <cstdint>
#include <memory>
#include <random>
#include <span>
#include <string>
#include <vector>

#include "motion/coordinates.hpp"
#include "motion/corpus.hpp"

namespace chor::train {

struct Sequences {
  int dims = 0;
  int condition = 0;  // the last values of each frame, read and never predicted (a partner's leader)
  int predicted() const { return dims - condition; }
  std::vector<std::string> names;
  std::vector<std::vector<float>> frames;  // per clip: [frames, dims], normalized
  std::size_t length(std::size_t clip) const { return frames[clip].size() / static_cast<std::size_t>(dims); }
};

// The corpus as the network reads it: every clip's frames in the run's
// coordinates (model frames, `dims` values each: positions only in World
// coordinates; FrameCodec::width()) and the normalization of those training
// frames. The trainer, validation, the baselines and chor eval take this;
// nothing writes it to disk.
struct ModelFrames {
  struct Entry {
    std::string name;
    Split split = Split::Train;
    std::span<const float> frames;                    // [frames, dims]
    std::shared_ptr<const std::vector<float>> owned;  // what `frames` lies in; null: the corpus's own positions
  };
  int dims = 0;
  // The last `condition` values of each frame are read and never predicted
  // (a partner model's leader, train/partner_frames.hpp); 0 for a solo model.
  int condition = 0;
  Normalization normalization;
  std::vector<Entry> entries;

  ModelFrames() = default;
  // The corpus's own frames as model frames, unconverted (world
  // coordinates), with its normalization. Implicit, so that code holding a
  // corpus already in the network's frames passes it as it is. The entries
  // point at the corpus's positions: the corpus must outlive them.
  ModelFrames(const Corpus& corpus);  // NOLINT(google-explicit-constructor)
};

// The corpus in `codec`'s coordinates, normalized by its own training frames
// (kMinStd); world entries point at the corpus's positions (no copy) and keep
// its normalization, bit for bit as before coordinates existed.
ModelFrames model_frames(const Corpus& corpus, const FrameCodec& codec);
// One clip's entry (world: pointing at its positions).
ModelFrames::Entry model_entry(const CorpusClip& clip, const FrameCodec& codec);

// Per-dimension mean and std of the training entries' frames (kMinStd floor).
Normalization training_normalization(const ModelFrames& frames);

// A corpus whose clips hold world or root-relative frames (both joints x 3
// wide, so they fit a Clip) and their normalization: for tools and tests that
// want clips. Rotation frames do not fit one (std::logic_error).
Corpus in_coordinates(const Corpus& corpus, Coordinates coords);

// The entries of one split, (x - mean) / std per dimension.
Sequences normalized_sequences(const ModelFrames& frames, Split split);

struct WindowRef {
  std::size_t clip = 0, start = 0;
};

// The windows of a global batch of B that one rank of a data-parallel job
// takes: [first, first + count), contiguous and in rank order, so that the
// ranks together take every window of the batch exactly once.
struct Shard {
  int first = 0, count = 0;
};
Shard shard_of(int batch, int rank, int ranks);

// Copies windows [first, first + count) of `refs` into out [window, count, dims].
void gather_windows(const Sequences& seqs, const std::vector<WindowRef>& refs, std::size_t first, std::size_t count,
                    int window, std::vector<float>& out);

// Uniform over every window position of every clip long enough (so longer
// clips are drawn more often). Its generator state is saved in checkpoints.
class WindowSampler {
 public:
  WindowSampler(const Sequences& seqs, int window, std::uint64_t seed);
  // Draws the `batch` windows of a step and copies the shard's of them into
  // out [window, shard.count, dims]: every rank draws the whole batch (the
  // generator advances the same way whatever the shard) and keeps its part.
  void sample(int batch, std::vector<float>& out) { sample(batch, out, {0, batch}); }
  void sample(int batch, std::vector<float>& out, Shard shard);
  // Truncated BPTT: lane b continues its clip where its last window ended
  // (windows overlap by one frame: the last target is the next first input);
  // a lane whose clip runs out starts at a random window. restarted[b] says
  // which lanes began afresh, so that their carried state is reset. With a
  // shard, only its lanes are copied and reported (restarted[b - first]).
  void sample_sequential(int batch, std::vector<float>& out, std::vector<bool>& restarted) {
    sample_sequential(batch, out, restarted, {0, batch});
  }
  void sample_sequential(int batch, std::vector<float>& out, std::vector<bool>& restarted, Shard shard);
  const std::vector<WindowRef>& lanes() const { return lanes_; }
  void set_lanes(std::vector<WindowRef> lanes);
  std::string rng_state() const;
  void set_rng_state(const std::string& state);
  std::size_t positions() const { return total_; }

 private:
  const Sequences& seqs_;
  int window_;
  std::vector<std::size_t> prefix_;  // windows in clips before clip i
  std::size_t total_ = 0;
  std::mt19937_64 rng_;
  std::vector<WindowRef> refs_;
  std::vector<WindowRef> lanes_;  // where each lane's next window starts (truncated BPTT)
  WindowRef random_window();
};

// Non-overlapping windows from the start of every clip long enough, at most `max` of them.
std::vector<WindowRef> fixed_windows(const Sequences& seqs, int window, std::size_t max);

}  // namespace chor::train
