// Dropout between the LSTM layers in training (TrainConfig::dropout): the
// masks nn::model_loss multiplies the outputs of every layer but the top one
// by (nn::LayerDropout), drawn for one training step.
#pragma once

#include "nn/model.hpp"
#include "train/windows.hpp"

namespace chor::train {

struct TrainConfig;

// The masks of training step `step` for the shard's lanes: [layers - 1][T,
// count, H], each value 0 (with probability p = config.dropout) or 1/(1-p).
// Lane b's values are drawn from (seed, step, layer, b) alone, b its place in
// the global batch: a resumed run draws the same masks without keeping any
// state, and the ranks of a job draw what one process draws for their lanes.
// p = 0: no masks, and nothing drawn.
void draw_dropout_masks(const TrainConfig& config, long step, Shard shard, nn::LayerDropout<float>& out);

}  // namespace chor::train
