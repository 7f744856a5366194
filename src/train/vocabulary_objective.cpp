#include "train/vocabulary_objective.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include "common/splitmix.hpp"
#include "train/training_input.hpp"

namespace chor::train {

using nlohmann::json;

namespace {

json number_or_null(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

// z [rows, Z] with each row another phrase's: row i takes row (i + rows / 2) mod rows, a phrase far from it.
std::vector<float> rotated_codes(const std::vector<float>& z, std::size_t rows, std::size_t Z) {
  std::vector<float> out(z.size());
  for (std::size_t i = 0; i < rows; ++i)
    std::copy_n(z.begin() + static_cast<std::ptrdiff_t>(((i + rows / 2) % rows) * Z), Z,
                out.begin() + static_cast<std::ptrdiff_t>(i * Z));
  return out;
}

}  // namespace

json to_json(const VocabularyMetrics& m) {
  return {{"windows", m.windows},
          {"phrases", m.phrases},
          {"val_nll", number_or_null(m.nll)},
          {"val_kl_per_phrase", number_or_null(m.kl)},
          {"val_nll_shuffled_z", number_or_null(m.nll_shuffled)},
          {"val_nll_zero_z", number_or_null(m.nll_zero)},
          {"active_units", m.active_units}};
}

VocabularyObjective::VocabularyObjective(const TrainConfig& config, double fps)
    : layout_(nn::make_vae_layout(model::vae_config(config.model, *config.vocabulary))),
      shape_(*config.vocabulary),
      decoder_training_(config),
      seq_(config.seq),
      seed_(config.seed),
      fps_(fps) {
  decoder_training_.model = layout_.decoder.config;
  decoder_training_.seq = phrases_in(seq_) * layout_.config.phrase;
}

double VocabularyObjective::beta_at(long step) const {
  if (shape_.kl_anneal_steps <= 0) return shape_.beta;
  return shape_.beta * std::min(1.0, static_cast<double>(step) / static_cast<double>(shape_.kl_anneal_steps));
}

// eps [K * count, Z], row k * count + b: window shard.first + b's phrase k, from (seed, step, window) alone.
void VocabularyObjective::draw_noise(Shard shard, long step) {
  const std::size_t K = phrases_in(seq_), Z = layout_.config.latent(), count = shard.count;
  eps_.resize(K * count * Z);
  for (std::size_t b = 0; b < count; ++b) {
    std::mt19937_64 rng(splitmix64_mix(seed_ ^ splitmix64_mix(static_cast<std::uint64_t>(step) * 1000003u + shard.first + b)));
    std::normal_distribution<float> normal(0.f, 1.f);
    for (std::size_t k = 0; k < K; ++k)
      for (std::size_t j = 0; j < Z; ++j) eps_[(k * count + b) * Z + j] = normal(rng);
  }
}

nn::VaeLoss VocabularyObjective::loss(const float* params, const float* batch, Shard shard, long step, float* grads) {
  draw_noise(shard, step);
  const nn::VaeTerms terms{.beta = beta_at(step), .free_bits = shape_.free_bits};
  // Null (the window itself) unless the run auto-conditions or adds noise.
  const nn::DecoderRead<float> read = [&](const std::vector<float>& window) {
    return network_input(layout_.decoder, params, window, decoder_training_, step, shard, feedback_, conditioned_,
                         noisy_);
  };
  return nn::vae_loss(layout_, params, batch, phrases_in(seq_), shard.count, eps_.data(), terms, ws_, grads, read);
}

VocabularyMetrics VocabularyObjective::metrics(const std::vector<float>& params, const WindowSet& v, int batch,
                                               bool full, Collective& comm) {
  VocabularyMetrics m;
  m.windows = v.refs.size();
  if (v.refs.empty()) return m;
  const int K = phrases_in(v.seq);
  const std::size_t Z = layout_.config.latent();
  const Shard mine = shard_of(static_cast<int>(v.refs.size()), comm.rank(), comm.size());
  std::vector<double> sums(4 + 2 * Z, 0.0);  // NLL, KL, shuffled and zero NLL; each dimension's sum of mu and mu^2
  std::vector<float> x, codes;
  const std::size_t end = static_cast<std::size_t>(mine.first + mine.count);
  for (std::size_t first = static_cast<std::size_t>(mine.first); first < end; first += static_cast<std::size_t>(batch)) {
    const int count = static_cast<int>(std::min(end - first, static_cast<std::size_t>(batch)));
    gather_windows(v.seqs, v.refs, first, static_cast<std::size_t>(count), v.seq + 1, x);
    const nn::VaeLoss own = nn::vae_loss(layout_, params.data(), x.data(), K, count, static_cast<const float*>(nullptr),
                                         {}, ws_, static_cast<float*>(nullptr));
    sums[0] += own.nll * count;
    sums[1] += own.kl * K * count;
    if (!full) continue;
    const std::size_t rows = static_cast<std::size_t>(K) * count;
    codes = ws_.z;
    for (std::size_t r = 0; r < rows; ++r)
      for (std::size_t j = 0; j < Z; ++j) sums[4 + j] += codes[r * Z + j], sums[4 + Z + j] += codes[r * Z + j] * codes[r * Z + j];
    const std::vector<float> shuffled = rotated_codes(codes, rows, Z), zero(codes.size(), 0.f);
    sums[2] += nn::vae_decode_nll(layout_, params.data(), x.data(), K, count, shuffled.data(), ws_) * count;
    sums[3] += nn::vae_decode_nll(layout_, params.data(), x.data(), K, count, zero.data(), ws_) * count;
  }
  comm.sum(sums.data(), sums.size());
  const double windows = static_cast<double>(m.windows), phrases = windows * K;
  m.phrases = static_cast<std::size_t>(phrases);
  m.nll = sums[0] / windows;
  m.kl = sums[1] / phrases;
  if (!full) return m;
  m.nll_shuffled = sums[2] / windows;
  m.nll_zero = sums[3] / windows;
  for (std::size_t j = 0; j < Z; ++j) {
    const double mean = sums[4 + j] / phrases, variance = sums[4 + Z + j] / phrases - mean * mean;
    if (variance > 0.01) ++m.active_units;
  }
  return m;
}

}  // namespace chor::train
