// What the network reads in a training step: the windows themselves, or, for
// long generation, a copy the network has partly written itself
// (auto-conditioning) and/or one with noise added (denoising).
#pragma once
#include <vector>

#include "nn/model.hpp"
#include "train/train_config.hpp"
#include "train/windows.hpp"

namespace chor::train {

// The frames the network reads in a training step under auto-conditioning
// [T, B, c], from the step's windows `batch` [T+1, B, c] (config.auto_condition > 0;
// B: this rank's windows, from batch's size).
void auto_condition_input(const nn::ModelLayout& layout, const float* params,
                          const std::vector<float>& batch, const TrainConfig& config, nn::ModelWorkspace<float>& ws,
                          std::vector<float>& input);

// What the network reads in training step `step` of the shard's windows
// `batch`: null for the windows themselves, else their auto-conditioned
// and/or noisy copy (in `conditioned`, `noisy`).
const float* network_input(const nn::ModelLayout& layout, const float* params,
                           const std::vector<float>& batch, const TrainConfig& config, long step, Shard shard,
                           nn::ModelWorkspace<float>& ws, std::vector<float>& conditioned, std::vector<float>& noisy);

}  // namespace chor::train
