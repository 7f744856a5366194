#include "nn/sampling.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace chor::nn {

namespace {

// Component k's log sigma in dimension d, floored at the head's minimum.
template <typename T>
double log_sigma(const HeadShape& s, const T* z, int k, int d) {
  const int sv = s.sigma_values();
  return std::max<double>(z[s.mixtures + k * sv + (sv == 1 ? 0 : d)], s.log_sigma_min);
}

// Component k's log weight, up to a constant: its logit over the weights'
// temperature, then its whole density tempered (SamplingControls).
template <typename T>
double tempered_logit(const HeadShape& s, const T* z, int k, const SamplingControls& ctl) {
  const double tau = ctl.component_temperature;
  double logit = z[k] / (ctl.temperature * tau);
  if (tau != 1) {
    double log_volume = 0;  // sum of the component's log sigmas over every dimension
    for (int d = 0; d < s.dims; ++d) log_volume += log_sigma(s, z, k, d);
    logit += (1 - 1 / tau) * log_volume;
  }
  return logit;
}

// The component drawn from softmax(logits / temperature) by inverse CDF at
// u in [0, 1), or the heaviest one. Three passes over the logits (their
// maximum, their sum, the pick) instead of a buffer: nothing is allocated
// per frame.
template <typename T, typename Uniform>
int pick_component(const HeadShape& s, const T* z, const SamplingControls& ctl, Uniform uniform) {
  const int m = s.mixtures;
  int k = 0;
  if (ctl.most_likely) {
    for (int j = 1; j < m; ++j)
      if (z[j] > z[k]) k = j;
    return k;
  }
  double top = tempered_logit(s, z, 0, ctl);
  for (int j = 1; j < m; ++j) top = std::max(top, tempered_logit(s, z, j, ctl));
  auto weight = [&](int j) { return std::exp(tempered_logit(s, z, j, ctl) - top); };
  double sum = 0;
  for (int j = 0; j < m; ++j) sum += weight(j);
  double u = uniform(sum);
  for (k = 0; k < m - 1; ++k) {
    const double w = weight(k);
    if (u < w) break;
    u -= w;
  }
  return k;
}

// Component k's mean plus its sigma (scaled) times normal(d) in every dimension d.
// Component k's draw in dimension d: its mean plus its sigma (scaled) times the normal number.
template <typename T>
double drawn_value(const HeadShape& s, const T* z, int k, const SamplingControls& ctl, double normal, int d) {
  const double mu = z[s.mixtures + s.mixtures * s.sigma_values() + k * s.dims + d];
  if (ctl.most_likely) return mu;
  return mu + ctl.sigma_scale * std::sqrt(ctl.component_temperature) * std::exp(log_sigma(s, z, k, d)) * normal;
}

template <typename T, typename Normal>
void draw_component(const HeadShape& s, const T* z, int k, const SamplingControls& ctl, Normal normal, T* out) {
  for (int d = 0; d < s.dims; ++d) out[d] = static_cast<T>(drawn_value(s, z, k, ctl, ctl.most_likely ? 0.0 : normal(d), d));
}

}  // namespace

template <typename T>
void sample_frame(const HeadShape& s, const T* z, const SamplingControls& ctl, std::mt19937_64& rng, T* out) {
  if (s.kind == HeadKind::Mse) {
    std::copy(z, z + s.dims, out);
    return;
  }
  const int k = pick_component(s, z, ctl, [&](double sum) {
    return std::uniform_real_distribution<double>(0, sum)(rng);
  });
  std::normal_distribution<double> normal(0, 1);
  draw_component(s, z, k, ctl, [&](int) { return normal(rng); }, out);
}

template <typename T>
void sample_frame(const HeadShape& s, const T* z, const SamplingControls& ctl, const SamplingNoise& noise, T* out,
                  ComponentBlend* blend) {
  if (s.kind == HeadKind::Mse) {
    std::copy(z, z + s.dims, out);
    return;
  }
  const int k = pick_component(s, z, ctl, [&](double sum) { return noise.component_uniform() * sum; });
  const double* normals = noise.normals();
  draw_component(s, z, k, ctl, [&](int d) { return normals[d]; }, out);
  if (blend) blend->apply(s, z, ctl, normals, k, out);
}

ComponentBlend::ComponentBlend(int dims, double frames) : decay_(std::exp(-1 / frames)), carry_(dims, 0.0) {
  if (!(frames > 0) || !std::isfinite(frames)) throw std::invalid_argument("ComponentBlend: frames must be positive");
}

template <typename T>
void ComponentBlend::apply(const HeadShape& s, const T* z, const SamplingControls& ctl, const double* normals, int k,
                           T* out) {
  if (static_cast<std::size_t>(s.dims) != carry_.size()) throw std::invalid_argument("ComponentBlend: wrong width");
  const int from = last_ >= 0 ? last_ : k;
  last_ = k;
  for (double& c : carry_) c *= decay_;
  if (from == k) {
    for (int d = 0; d < s.dims; ++d) out[d] = static_cast<T>(out[d] + carry_[d]);
    return;
  }
  // What the component drawn before would have drawn now with the same numbers, less this draw.
  for (int d = 0; d < s.dims; ++d) {
    carry_[d] += drawn_value(s, z, from, ctl, normals[d], d) - out[d];
    out[d] = static_cast<T>(out[d] + carry_[d]);
  }
}

double sigma_factor_at(const std::vector<SigmaKey>& schedule, double seconds, bool repeat) {
  if (schedule.empty()) return 1;
  if (repeat && schedule.back().seconds > 0) seconds = std::fmod(seconds, schedule.back().seconds);
  if (seconds <= schedule.front().seconds) return schedule.front().factor;
  for (std::size_t i = 1; i < schedule.size(); ++i) {
    const SigmaKey &a = schedule[i - 1], &b = schedule[i];
    if (seconds < b.seconds) return a.factor + (b.factor - a.factor) * (seconds - a.seconds) / (b.seconds - a.seconds);
  }
  return schedule.back().factor;
}

SamplingNoise::SamplingNoise(int dims, double frames, std::mt19937_64& rng)
    : rho_(std::exp(-1 / frames)), drive_(std::sqrt(1 - rho_ * rho_)),
      // Var of the second filter's output, for unit-variance input to the first: (1 + rho^2) / (1 - rho^2).
      scale_(std::sqrt((1 - rho_ * rho_) / (1 + rho_ * rho_))), first_(1 + dims), second_(1 + dims), out_(1 + dims) {
  if (!(frames > 0) || !std::isfinite(frames)) throw std::invalid_argument("SamplingNoise: frames must be positive");
  // Start in the filters' stationary state: run them for ten time constants.
  const int warm = static_cast<int>(std::ceil(10 * frames));
  for (int t = 0; t < warm; ++t) advance(rng);
}

void SamplingNoise::advance(std::mt19937_64& rng) {
  std::normal_distribution<double> normal(0, 1);
  for (std::size_t i = 0; i < out_.size(); ++i) {
    first_[i] = rho_ * first_[i] + drive_ * normal(rng);
    second_[i] = rho_ * second_[i] + drive_ * first_[i];
    out_[i] = scale_ * second_[i];
  }
}

double SamplingNoise::component_uniform() const {
  // The normal CDF of the component's number, kept inside (0, 1).
  const double u = 0.5 * std::erfc(-out_[0] / std::sqrt(2.0));
  return std::clamp(u, 1e-12, 1 - 1e-12);
}

template void sample_frame<float>(const HeadShape&, const float*, const SamplingControls&, std::mt19937_64&, float*);
template void sample_frame<double>(const HeadShape&, const double*, const SamplingControls&, std::mt19937_64&,
                                   double*);
template void sample_frame<float>(const HeadShape&, const float*, const SamplingControls&, const SamplingNoise&,
                                  float*, ComponentBlend*);
template void ComponentBlend::apply<float>(const HeadShape&, const float*, const SamplingControls&, const double*, int,
                                           float*);
template void ComponentBlend::apply<double>(const HeadShape&, const double*, const SamplingControls&, const double*,
                                            int, double*);
template void sample_frame<double>(const HeadShape&, const double*, const SamplingControls&, const SamplingNoise&,
                                   double*, ComponentBlend*);

}  // namespace chor::nn
