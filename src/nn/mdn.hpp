// The mixture density head (Bishop 1994; Graves 2013): a linear layer from the
// top LSTM's output to, per frame, m mixture logits, m log-widths (or m x c
// for a diagonal sigma) and m means of c values, and the negative
// log-likelihood of the next frame under that mixture, by log-sum-exp.
//   z = [alpha logits (m) | log sigma (m*s) | mu (m*c)],  s = 1 or c
//   NLL = -log sum_k softmax(alpha)_k N(target | mu_k, sigma_k^2 I)
#pragma once
#include <cstddef>
#include <vector>

namespace chor::nn {

struct MdnShape {
  int hidden = 0;      // input features (the top LSTM's H)
  int dims = 0;        // c: values a frame
  int mixtures = 0;    // m
  bool diagonal = false;  // a sigma per component and dimension instead of one per component
  double log_sigma_min = -9.21;  // log(1e-4): widths are floored here (no gradient below)

  int sigma_values() const { return diagonal ? dims : 1; }
  int outputs() const { return mixtures * (1 + sigma_values() + dims); }
  std::size_t parameters() const { return static_cast<std::size_t>(outputs()) * hidden + outputs(); }
};

template <typename T>
struct MdnWeights {
  T* weight;  // [outputs, hidden]
  T* bias;    // [outputs]
};

template <typename T>
MdnWeights<T> mdn_weights(const MdnShape& shape, T* base) {
  return {base, base + static_cast<std::size_t>(shape.outputs()) * shape.hidden};
}

// z [N, outputs] = h [N, hidden] W^T + b
template <typename T>
void mdn_project(const MdnShape& shape, const MdnWeights<T>& w, const T* h, int rows, T* z);

// The NLL of each target row [N, dims] given z [N, outputs], summed (not
// averaged) into the return value; dz (if not null) gets d(sum NLL * scale)/dz.
template <typename T>
double mdn_nll(const MdnShape& shape, const T* z, const T* target, int rows, T* dz, double scale);

// Backward of mdn_project: grads += dz^T h (weight), sum dz (bias); dh = dz W.
template <typename T>
void mdn_project_backward(const MdnShape& shape, const MdnWeights<T>& w, const T* h, const T* dz, int rows,
                          MdnWeights<T>& grads, T* dh);

}  // namespace chor::nn
