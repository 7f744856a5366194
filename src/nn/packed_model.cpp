#include "nn/packed_model.hpp"

#include "nn/lstm_kernels.hpp"

namespace chor::nn {

Precision precision_available(const ModelLayout& layout, Precision asked) {
  const bool bf16 = asked == Precision::BFloat16 && kernels::bf16_available() && kernels::applies(layout.config.hidden);
  return bf16 ? Precision::BFloat16 : Precision::Float32;
}

std::string precision_name(Precision precision) { return precision == Precision::BFloat16 ? "bf16" : "f32"; }

PackedModel::PackedModel(const ModelLayout& layout, const float* params, Precision asked)
    : layout_(layout), precision_(precision_available(layout, asked)),
      on_kernels_(kernels::applies(layout.config.hidden)),
      head_(head_weights(layout.head, params + layout.head_offset())) {
  const int layers = static_cast<int>(layout.lstm.size()), H = layout.config.hidden;
  for (int l = 0; l < layers; ++l) lstm_.push_back(layout.lstm[l].weights(params + layout.lstm_offset(l)));
  if (!on_kernels_) return;
  for (int l = 0; l < layers; ++l) {
    const int input = layout.lstm[l].input;
    const LstmWeights<const float>& w = lstm_[l];
    if (precision_ == Precision::BFloat16) {
      kernels::pack_bf16(w.w_hh, H, H, recurrent_bf16_.emplace_back(kernels::packed_bf16_size(H, H)).data());
      kernels::pack_bf16(w.w_ih, input, H, input_bf16_.emplace_back(kernels::packed_bf16_size(input, H)).data());
    } else {
      kernels::pack_forward(w.w_hh, H, H, recurrent_.emplace_back(kernels::packed_forward_size(H, H)).data());
      kernels::pack_forward(w.w_ih, input, H, input_.emplace_back(kernels::packed_forward_size(input, H)).data());
    }
  }
}

}  // namespace chor::nn
