#include "train/windows.hpp"

#include <algorithm>
#include <sstream>
#include <stdexcept>

#include <fmt/format.h>

#include "common/errors.hpp"

namespace chor::train {

ModelFrames::ModelFrames(const Corpus& corpus)
    : dims(static_cast<int>(corpus.skeleton.size() * 3)), normalization(corpus.normalization) {
  for (const CorpusClip& cc : corpus.clips) entries.push_back({cc.clip.name, cc.split, cc.clip.positions, nullptr});
}

ModelFrames model_frames(const Corpus& corpus, const FrameCodec& codec) {
  if (codec.coords() == Coordinates::World) return ModelFrames(corpus);
  ModelFrames out;
  out.dims = codec.width();
  for (const CorpusClip& cc : corpus.clips) out.entries.push_back(model_entry(cc, codec));
  out.normalization = training_normalization(out);
  return out;
}

ModelFrames::Entry model_entry(const CorpusClip& cc, const FrameCodec& codec) {
  if (codec.coords() == Coordinates::World) return {cc.clip.name, cc.split, cc.clip.positions, nullptr};
  auto frames = std::make_shared<const std::vector<float>>(codec.encode_clip(cc.clip));
  return {cc.clip.name, cc.split, *frames, frames};
}

Normalization training_normalization(const ModelFrames& frames) {
  std::vector<std::span<const float>> train;
  for (const ModelFrames::Entry& e : frames.entries)
    if (e.split == Split::Train) train.push_back(e.frames);
  return normalization_of(static_cast<std::size_t>(frames.dims), train);
}

Corpus in_coordinates(const Corpus& corpus, Coordinates coords) {
  if (coords == Coordinates::Rotations)
    throw std::logic_error("in_coordinates: rotation frames do not fit a Clip (use model_frames)");
  Corpus out = corpus;
  if (coords == Coordinates::World) return out;
  for (CorpusClip& cc : out.clips) cc.clip.positions = encode_clip(coords, cc.clip);
  out.normalization = compute_normalization(out);
  return out;
}

Sequences normalized_sequences(const ModelFrames& frames, Split split) {
  Sequences s;
  s.dims = frames.dims;
  s.condition = frames.condition;
  const auto& mean = frames.normalization.mean;
  const auto& std = frames.normalization.std;
  for (const ModelFrames::Entry& e : frames.entries) {
    if (e.split != split) continue;
    std::vector<float> f(e.frames.size());
    for (std::size_t i = 0; i < f.size(); ++i) {
      const std::size_t d = i % static_cast<std::size_t>(s.dims);
      f[i] = (e.frames[i] - mean[d]) / std[d];
    }
    s.names.push_back(e.name);
    s.frames.push_back(std::move(f));
  }
  return s;
}

void gather_windows(const Sequences& seqs, const std::vector<WindowRef>& refs, std::size_t first, std::size_t count,
                    int window, std::vector<float>& out) {
  const std::size_t dims = static_cast<std::size_t>(seqs.dims);
  out.resize(static_cast<std::size_t>(window) * count * dims);
  for (std::size_t b = 0; b < count; ++b) {
    const WindowRef& r = refs[first + b];
    const float* src = seqs.frames[r.clip].data() + r.start * dims;
    for (int t = 0; t < window; ++t)
      std::copy(src + t * dims, src + (t + 1) * dims, out.data() + (static_cast<std::size_t>(t) * count + b) * dims);
  }
}

WindowSampler::WindowSampler(const Sequences& seqs, int window, std::uint64_t seed)
    : seqs_(seqs), window_(window), rng_(seed) {
  for (std::size_t c = 0; c < seqs.frames.size(); ++c) {
    prefix_.push_back(total_);
    const std::size_t n = seqs.length(c);
    if (n >= static_cast<std::size_t>(window)) total_ += n - window + 1;
  }
  if (total_ == 0) {
    std::size_t longest = 0;
    for (std::size_t c = 0; c < seqs.frames.size(); ++c) longest = std::max(longest, seqs.length(c));
    throw ParameterError(fmt::format("--seq {}: windows of {} frames are longer than every training clip "
                                     "(the longest has {} frames)",
                                     window - 1, window, longest));
  }
}

WindowRef WindowSampler::random_window() {
  // rng() % total: portable across standard libraries (the bias is below 1e-12).
  const std::size_t pos = rng_() % total_;
  const auto it = std::upper_bound(prefix_.begin(), prefix_.end(), pos) - 1;
  return {static_cast<std::size_t>(it - prefix_.begin()), pos - *it};
}

Shard shard_of(int batch, int rank, int ranks) {
  const auto edge = [&](int r) { return static_cast<int>(static_cast<long>(batch) * r / ranks); };
  return {edge(rank), edge(rank + 1) - edge(rank)};
}

void WindowSampler::sample(int batch, std::vector<float>& out, Shard shard) {
  refs_.resize(static_cast<std::size_t>(batch));
  for (WindowRef& r : refs_) r = random_window();
  gather_windows(seqs_, refs_, static_cast<std::size_t>(shard.first), static_cast<std::size_t>(shard.count), window_,
                 out);
}

void WindowSampler::sample_sequential(int batch, std::vector<float>& out, std::vector<bool>& restarted, Shard shard) {
  const std::size_t n = static_cast<std::size_t>(batch);
  restarted.assign(static_cast<std::size_t>(shard.count), false);
  if (lanes_.size() != n) lanes_.clear();
  for (std::size_t b = 0; b < n; ++b) {
    if (b == lanes_.size()) lanes_.push_back({0, seqs_.length(0)});  // a lane that has no clip yet
    WindowRef& lane = lanes_[b];
    if (lane.start + window_ > seqs_.length(lane.clip)) {
      lane = random_window();
      const int local = static_cast<int>(b) - shard.first;
      if (local >= 0 && local < shard.count) restarted[static_cast<std::size_t>(local)] = true;
    }
  }
  gather_windows(seqs_, lanes_, static_cast<std::size_t>(shard.first), static_cast<std::size_t>(shard.count), window_,
                 out);
  for (WindowRef& lane : lanes_) lane.start += window_ - 1;
}

void WindowSampler::set_lanes(std::vector<WindowRef> lanes) {
  for (const WindowRef& l : lanes)
    if (l.clip >= seqs_.frames.size()) throw InputError("checkpoint", 0, "lanes", "names a clip the corpus lacks");
  lanes_ = std::move(lanes);
}

std::string WindowSampler::rng_state() const {
  std::ostringstream ss;
  ss << rng_;
  return ss.str();
}

void WindowSampler::set_rng_state(const std::string& state) {
  std::istringstream ss(state);
  ss >> rng_;
  if (!ss) throw InputError("checkpoint", 0, "rng", "is not a saved generator state");
}

std::vector<WindowRef> fixed_windows(const Sequences& seqs, int window, std::size_t max) {
  std::vector<WindowRef> all;
  for (std::size_t c = 0; c < seqs.frames.size(); ++c)
    for (std::size_t s = 0; s + window <= seqs.length(c); s += window) all.push_back({c, s});
  if (all.size() <= max) return all;
  // Evenly spaced over all clips, not just the first ones.
  std::vector<WindowRef> some;
  for (std::size_t i = 0; i < max; ++i) some.push_back(all[i * all.size() / max]);
  return some;
}

}  // namespace chor::train
