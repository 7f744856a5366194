#include "train/training_input.hpp"

#include <cstdint>
#include <random>

namespace chor::train {

// ---------------------------------------------------------------- auto-conditioning

// (See TrainConfig::auto_condition.) Frames t with (t / N) odd come from the network's own
// prediction at t - 1 (the most likely component's mean, added to the frame
// it read there with a delta target). N forward passes, each on the frames of
// the pass before: after pass k the first k frames of every own segment are
// exactly what a most-likely generation would read. Feeding back unbiased
// samples instead blew up: the network learned wide sigmas on its own
// segments and generation then diverged to kilometres within a minute.
void auto_condition_input(const nn::ModelLayout& layout, const float* params,
                          const std::vector<float>& batch, const TrainConfig& config, nn::ModelWorkspace<float>& ws,
                          std::vector<float>& input) {
  // A frame is `width` values; the network predicts and feeds back the first
  // c of them (a partner's own frame: its leader's values stay the recording's).
  const int T = config.seq, c = config.model.input, width = config.model.read_width(), N = config.auto_condition;
  const int B = static_cast<int>(batch.size() / (static_cast<std::size_t>(T + 1) * width));  // this rank's windows
  const std::size_t frame = static_cast<std::size_t>(B) * width, outputs = layout.head.outputs();
  input.assign(batch.begin(), batch.begin() + static_cast<std::ptrdiff_t>(T * frame));
  std::vector<float> mean(c);
  std::mt19937_64 unused;  // the most likely mean draws nothing
  for (int pass = 0; pass < N && N < T; ++pass) {
    nn::model_forward<float>(layout, params, input.data(), T, B, ws, nullptr);
    for (int t = N; t < T; ++t) {
      if ((t / N) % 2 == 0) continue;
      for (int b = 0; b < B; ++b) {
        nn::sample_frame(layout.head, ws.z.data() + (static_cast<std::size_t>(t - 1) * B + b) * outputs,
                         {.most_likely = true}, unused, mean.data());
        const float* read = input.data() + (t - 1) * frame + static_cast<std::size_t>(b) * width;
        float* next = input.data() + t * frame + static_cast<std::size_t>(b) * width;
        for (int d = 0; d < c; ++d) next[d] = config.model.delta ? read[d] + mean[d] : mean[d];
      }
    }
  }
}

// ---------------------------------------------------------------- denoising

namespace {

// The noisy copy of a batch's first T frames [T, B, c] that denoising training
// reads: per window and value one offset ~ N(0, s^2), per frame jitter
// ~ N(0, (s/2)^2). Drawn from (seed, step) alone, so a resumed run draws the
// same noise without keeping any state.
void add_input_noise(const std::vector<float>& batch, const TrainConfig& config, long step, Shard shard,
                     std::vector<float>& noisy) {
  // Noise on what the network predicts and reads back, not on a partner's
  // leader: generation reads the leader as recorded.
  const std::size_t B = config.batch, width = config.model.read_width(), c = config.model.input, frame = B * c;
  std::seed_seq seq{static_cast<std::uint32_t>(config.seed), static_cast<std::uint32_t>(config.seed >> 32),
                    static_cast<std::uint32_t>(step), static_cast<std::uint32_t>(step >> 32), 0x6e6f6973u};
  std::mt19937_64 rng(seq);
  std::normal_distribution<float> offset(0.f, static_cast<float>(config.input_noise)),
      jitter(0.f, static_cast<float>(config.input_noise / 2));
  std::vector<float> offsets(frame);
  for (float& o : offsets) o = offset(rng);
  // The whole batch's noise is drawn, in order, and the shard's lanes keep theirs.
  const std::size_t first = static_cast<std::size_t>(shard.first), count = static_cast<std::size_t>(shard.count);
  noisy.assign(batch.begin(), batch.begin() + static_cast<std::ptrdiff_t>(config.seq * count * width));
  for (std::size_t t = 0, i = 0; t < static_cast<std::size_t>(config.seq); ++t)
    for (std::size_t b = 0; b < B; ++b)
      for (std::size_t d = 0; d < c; ++d, ++i) {
        const float j = jitter(rng);
        if (b < first || b >= first + count) continue;
        const std::size_t local = (t * count + b - first) * width + d;
        noisy[local] = batch[local] + offsets[i % frame] + j;
      }
}

}  // namespace

// ---------------------------------------------------------------- the step's input

const float* network_input(const nn::ModelLayout& layout, const float* params,
                           const std::vector<float>& batch, const TrainConfig& config, long step, Shard shard,
                           nn::ModelWorkspace<float>& ws, std::vector<float>& conditioned, std::vector<float>& noisy) {
  const float* read = nullptr;
  if (config.auto_condition > 0) {
    auto_condition_input(layout, params, batch, config, ws, conditioned);
    read = conditioned.data();
  }
  if (config.input_noise > 0) {
    add_input_noise(read ? conditioned : batch, config, step, shard, noisy);
    read = noisy.data();
  }
  return read;
}

}  // namespace chor::train
