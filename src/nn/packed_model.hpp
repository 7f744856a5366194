// A model's weights as inference reads them: each LSTM layer's W_hh and W_ih
// rearranged once for the AVX-512 kernels, in float32 or bfloat16, from
// parameters that stay as they are while it lives (generation, validation,
// evaluation). Training, whose weights change at every step, never builds
// one: its passes pack W_hh themselves (model_loss in model.hpp).
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "nn/model.hpp"

namespace chor::nn {

enum class Precision { Float32, BFloat16 };

// What a model of `layout` packed with `asked` runs in here: bfloat16 only
// where asked, the CPU has AVX512_BF16 and the kernels apply to its layers.
Precision precision_available(const ModelLayout& layout, Precision asked);
std::string precision_name(Precision precision);  // "f32" | "bf16"

class PackedModel {
 public:
  // Reads params (layout.parameters() values), which must outlive the
  // PackedModel unchanged: the biases, peepholes and head are read in place.
  PackedModel(const ModelLayout& layout, const float* params, Precision asked = Precision::Float32);

  const ModelLayout& layout() const { return layout_; }
  Precision precision() const { return precision_; }
  // Whether the layers run on the AVX-512 kernels; otherwise on the BLAS, from
  // the parameters alone (no AVX-512 here, or H not a multiple of 16).
  bool on_kernels() const { return on_kernels_; }

  const LstmWeights<const float>& lstm(int layer) const { return lstm_[layer]; }
  const HeadWeights<const float>& head() const { return head_; }
  // The panels of layer `layer` (kernels::pack_forward, kernels::pack_bf16);
  // null where this precision or the BLAS path does not use them.
  const float* recurrent(int layer) const { return panel(recurrent_, layer); }
  const float* input(int layer) const { return panel(input_, layer); }
  const std::uint16_t* recurrent_bf16(int layer) const { return panel(recurrent_bf16_, layer); }
  const std::uint16_t* input_bf16(int layer) const { return panel(input_bf16_, layer); }

 private:
  template <typename P>
  static const P* panel(const std::vector<std::vector<P>>& panels, int layer) {
    return panels.empty() ? nullptr : panels[layer].data();
  }

  ModelLayout layout_;
  Precision precision_;
  bool on_kernels_;
  std::vector<LstmWeights<const float>> lstm_;
  HeadWeights<const float> head_;
  std::vector<std::vector<float>> recurrent_, input_;
  std::vector<std::vector<std::uint16_t>> recurrent_bf16_, input_bf16_;
};

// The head's outputs for x [T, B, w] (w = the config's read_width()) in ws.z
// [T*B, outputs], from and into `state` (null: from zeros, not kept), as
// model_forward does on the parameters. A single step (generation) runs every
// layer and the head in one OpenMP region; its kernel reads W_ih [4H, w] of
// any width w (the panels' K loop has no multiple to meet).
void model_forward(const PackedModel& model, const float* x, int steps, int batch, ModelWorkspace<float>& ws,
                   RecurrentState<float>* state);

// model_loss's value without its backward pass, on packed weights (validation).
double model_loss(const PackedModel& model, const float* x, int steps, int batch, ModelWorkspace<float>& ws,
                  RecurrentState<float>* state = nullptr);

}  // namespace chor::nn
