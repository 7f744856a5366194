#include "train/optimizer.hpp"

#include <omp.h>

#include <cmath>
#include <numeric>

#include <fmt/format.h>

#include "common/errors.hpp"

namespace chor::train {

OptimizerKind parse_optimizer(const std::string& name) {
  if (name == "rmsprop") return OptimizerKind::RMSProp;
  if (name == "adam") return OptimizerKind::Adam;
  throw ParameterError(fmt::format("--optimizer: '{}' is not rmsprop or adam", name));
}

std::string to_string(OptimizerKind kind) { return kind == OptimizerKind::RMSProp ? "rmsprop" : "adam"; }

void OptimizerConfig::validate() const {
  auto need = [](bool ok, const char* field, const char* what) {
    if (!ok) throw ParameterError(fmt::format("{}: {}", field, what));
  };
  need(lr > 0 && std::isfinite(lr), "--lr", "must be a positive number");
  need(rms_decay > 0 && rms_decay < 1, "rms_decay", "must be between 0 and 1");
  need(beta1 >= 0 && beta1 < 1 && beta2 > 0 && beta2 < 1, "betas", "must be in [0, 1)");
  need(eps > 0, "eps", "must be positive");
  need(weight_decay >= 0 && std::isfinite(weight_decay), "--weight-decay", "must be zero or positive");
  need(clip_norm >= 0 && std::isfinite(clip_norm), "--clip", "must be zero (off) or positive");
}

// The squared norm in per-thread partial sums added in thread order, so that
// a run is reproducible for a given thread count (an OpenMP reduction adds
// them in whatever order the threads finish).
double squared_norm(const std::vector<float>& v) {
  std::vector<double> partial(static_cast<std::size_t>(omp_get_max_threads()), 0.0);
  const long n = static_cast<long>(v.size());
#pragma omp parallel
  {
    const int id = omp_get_thread_num(), threads = omp_get_num_threads();
    const long begin = n * id / threads, end = n * (id + 1) / threads;
    double sum = 0;
    for (long i = begin; i < end; ++i) sum += static_cast<double>(v[i]) * v[i];
    partial[id] = sum;
  }
  return std::accumulate(partial.begin(), partial.end(), 0.0);
}

double clip_gradient_norm(std::vector<float>& grads, double max_norm) {
  const double norm = std::sqrt(squared_norm(grads));
  if (max_norm > 0 && norm > max_norm) {
    const float scale = static_cast<float>(max_norm / (norm + 1e-6));
    const long n = static_cast<long>(grads.size());
#pragma omp parallel for schedule(static)
    for (long i = 0; i < n; ++i) grads[i] *= scale;
  }
  return norm;
}

void optimizer_step(const OptimizerConfig& c, OptimizerState& s, std::vector<float>& params, std::vector<float>& grads) {
  const std::size_t n = params.size();
  if (s.second.size() != n) s.second.assign(n, 0.f);
  if (c.kind == OptimizerKind::Adam && s.first.size() != n) s.first.assign(n, 0.f);
  ++s.step;
  const float lr = static_cast<float>(c.lr), eps = static_cast<float>(c.eps), wd = static_cast<float>(c.weight_decay);
  if (c.kind == OptimizerKind::RMSProp) {
    // v = a v + (1 - a) g^2;  p -= lr g / (sqrt(v) + eps)   (as torch.optim.RMSprop)
    const float a = static_cast<float>(c.rms_decay);
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < n; ++i) {
      const float g = grads[i] + wd * params[i];
      s.second[i] = a * s.second[i] + (1 - a) * g * g;
      params[i] -= lr * g / (std::sqrt(s.second[i]) + eps);
    }
    return;
  }
  const double b1 = c.beta1, b2 = c.beta2, t = static_cast<double>(s.step);
  const float step = static_cast<float>(c.lr / (1 - std::pow(b1, t)));
  const float correct2 = static_cast<float>(1 / std::sqrt(1 - std::pow(b2, t)));
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    const float g = grads[i] + wd * params[i];
    s.first[i] = static_cast<float>(b1) * s.first[i] + static_cast<float>(1 - b1) * g;
    s.second[i] = static_cast<float>(b2) * s.second[i] + static_cast<float>(1 - b2) * g * g;
    params[i] -= step * s.first[i] / (std::sqrt(s.second[i]) * correct2 + eps);
  }
}

}  // namespace chor::train
