// The output head: a linear layer from the top LSTM's output, then a loss.
// The mixture density head (Bishop 1994; Graves 2013), the paper's: per frame
// m mixture logits, m log-widths (or m x c for a diagonal sigma) and m means
// of c values, and the negative log-likelihood of the target under that
// mixture, by log-sum-exp.
//   z = [alpha logits (m) | log sigma (m*s) | mu (m*c)],  s = 1 or c
//   NLL = -log sum_k softmax(alpha)_k N(target | mu_k, sigma_k^2 I)
// The regression head, the paper's Figure 3 baseline: z = the prediction (c
// values), loss = mean squared error.
#pragma once
#include <cstddef>
#include <vector>

namespace chor::nn {

enum class HeadKind { Mdn, Mse };

struct HeadShape {
  int hidden = 0;      // input features (the top LSTM's H)
  int dims = 0;        // c: values a frame
  int mixtures = 0;    // m
  bool diagonal = false;  // a sigma per component and dimension instead of one per component
  double log_sigma_min = -9.21;  // log(1e-4): widths are floored here (no gradient below)
  HeadKind kind = HeadKind::Mdn;

  int sigma_values() const { return diagonal ? dims : 1; }
  int outputs() const { return kind == HeadKind::Mse ? dims : mixtures * (1 + sigma_values() + dims); }
  std::size_t parameters() const { return static_cast<std::size_t>(outputs()) * hidden + outputs(); }
};

// HeadWeights<const T> reads the parameters, HeadWeights<T> writes gradients.
template <typename T>
struct HeadWeights {
  T* weight;  // [outputs, hidden]
  T* bias;    // [outputs]
};

template <typename T>
HeadWeights<T> head_weights(const HeadShape& shape, T* base) {
  return {base, base + static_cast<std::size_t>(shape.outputs()) * shape.hidden};
}

// z [N, outputs] = h [N, hidden] W^T + b; bf16 (float only, needs nn::gemm_bf16_available()): the product in
// bfloat16 with float32 sums (mixed-precision training).
template <typename T>
void head_project(const HeadShape& shape, const HeadWeights<const T>& w, const T* h, int rows, T* z, bool bf16 = false);

// The NLL of each target row [N, dims] given z [N, outputs], summed (not
// averaged) into the return value; dz (if not null) gets d(sum NLL * scale)/dz.
template <typename T>
double mdn_nll(const HeadShape& shape, const T* z, const T* target, int rows, T* dz, double scale);

// Sum over rows of the mean squared error per value; dz (if not null) gets scale * d/dz.
template <typename T>
double mse_loss(const HeadShape& shape, const T* z, const T* target, int rows, T* dz, double scale);

// The head's point prediction of each row [N, dims]: the mixture's mean
// (sum_k alpha_k mu_k) for the MDN, z itself for regression.
template <typename T>
void point_prediction(const HeadShape& shape, const T* z, int rows, T* out);

// Backward of head_project: grads += dz^T h (weight), sum dz (bias); dh = dz W (bf16: both products in bfloat16).
template <typename T>
void head_project_backward(const HeadShape& shape, const HeadWeights<const T>& w, const T* h, const T* dz, int rows,
                          HeadWeights<T>& grads, T* dh, bool bf16 = false);

}  // namespace chor::nn
