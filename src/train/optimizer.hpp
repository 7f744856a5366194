// Optimizers over the flat parameter buffer: RMSProp (the paper's) and Adam,
// with gradient-norm clipping and optional (L2) weight decay.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

namespace chor::train {

enum class OptimizerKind { RMSProp, Adam };
OptimizerKind parse_optimizer(const std::string& name);
std::string to_string(OptimizerKind kind);

struct OptimizerConfig {
  OptimizerKind kind = OptimizerKind::RMSProp;
  double lr = 1e-3;
  double rms_decay = 0.99;            // RMSProp's moving average of g^2 (PyTorch's alpha)
  double beta1 = 0.9, beta2 = 0.999;  // Adam
  double eps = 1e-8;
  double weight_decay = 0;  // off by default
  double clip_norm = 1.0;   // 0: no clipping
  void validate() const;    // ParameterError naming the field
};

// Moments, sized like the parameters; `step` counts updates (Adam's bias correction).
struct OptimizerState {
  std::vector<float> first, second;
  std::uint64_t step = 0;
};

// The gradient's L2 norm; if above max_norm (> 0), scales g down to it.
double clip_gradient_norm(std::vector<float>& grads, double max_norm);

// One update of params from grads (which it may modify: weight decay is added to them).
void optimizer_step(const OptimizerConfig& config, OptimizerState& state, std::vector<float>& params,
                    std::vector<float>& grads);

}  // namespace chor::train
