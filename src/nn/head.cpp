#include "nn/head.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "nn/blas.hpp"
#include "nn/gemm_bf16.hpp"

namespace chor::nn {

template <typename T>
void head_project(const HeadShape& shape, const HeadWeights<const T>& w, const T* h, int rows, T* z, bool bf16) {
  const int out = shape.outputs();
  broadcast_rows(w.bias, rows, out, z);
  gemm_in(bf16, false, true, rows, out, shape.hidden, T(1), h, shape.hidden, w.weight, shape.hidden, T(1), z, out);
}

namespace {

// One frame: returns its NLL; fills dz (if not null) with scale * dNLL/dz.
// `log_p`, `alpha` and `inv_var` are scratch of m, m and m * sigma_values.
// Computed in double whatever T is: the exponentials of far-away targets
// would overflow float. Each sigma's exp is taken once (c times fewer with
// the isotropic sigma).
template <typename T>
double frame_nll(const HeadShape& s, const T* z, const T* target, T* dz, double scale, double* log_p, double* alpha,
                 double* inv_var) {
  const int m = s.mixtures, c = s.dims, sv = s.sigma_values();
  const T* za = z;
  const T* zs = z + m;
  const T* zm = z + m + m * sv;
  // log softmax of the mixture logits
  double zmax = za[0];
  for (int k = 1; k < m; ++k) zmax = std::max<double>(zmax, za[k]);
  double zsum = 0;
  for (int k = 0; k < m; ++k) zsum += std::exp(za[k] - zmax);
  const double log_norm = zmax + std::log(zsum);
  const double half_log_2pi = 0.5 * std::log(2 * std::numbers::pi);
  for (int j = 0; j < m * sv; ++j) inv_var[j] = std::exp(-2 * std::max<double>(zs[j], s.log_sigma_min));
  for (int k = 0; k < m; ++k) {
    alpha[k] = std::exp(za[k] - log_norm);
    double lp = za[k] - log_norm - c * half_log_2pi;
    if (sv == 1) {
      double squares = 0;
      for (int d = 0; d < c; ++d) {
        const double diff = static_cast<double>(target[d]) - zm[k * c + d];
        squares += diff * diff;
      }
      lp -= 0.5 * squares * inv_var[k] + c * std::max<double>(zs[k], s.log_sigma_min);
    } else {
      for (int d = 0; d < c; ++d) {
        const double diff = static_cast<double>(target[d]) - zm[k * c + d];
        lp -= 0.5 * diff * diff * inv_var[k * c + d] + std::max<double>(zs[k * c + d], s.log_sigma_min);
      }
    }
    log_p[k] = lp;
  }
  double pmax = log_p[0];
  for (int k = 1; k < m; ++k) pmax = std::max(pmax, log_p[k]);
  double psum = 0;
  for (int k = 0; k < m; ++k) psum += std::exp(log_p[k] - pmax);
  const double lse = pmax + std::log(psum);
  if (dz) {
    for (int k = 0; k < m; ++k) {
      const double gamma = std::exp(log_p[k] - lse);  // the component's posterior responsibility
      dz[k] = static_cast<T>(scale * (alpha[k] - gamma));
      double dls_iso = 0;
      for (int d = 0; d < c; ++d) {
        const int j = sv == 1 ? k : k * c + d;
        const double diff = static_cast<double>(zm[k * c + d]) - target[d];
        dz[m + m * sv + k * c + d] = static_cast<T>(scale * gamma * diff * inv_var[j]);
        const double dls = gamma * (1 - diff * diff * inv_var[j]);
        if (sv == 1) dls_iso += dls;
        else dz[m + j] = static_cast<T>(zs[j] > s.log_sigma_min ? scale * dls : 0);
      }
      if (sv == 1) dz[m + k] = static_cast<T>(zs[k] > s.log_sigma_min ? scale * dls_iso : 0);
    }
  }
  return -lse;
}

}  // namespace

// Rows split over the OpenMP threads; the per-row NLLs are summed in row
// order afterwards, so the total does not depend on the thread count.
template <typename T>
double mdn_nll(const HeadShape& shape, const T* z, const T* target, int rows, T* dz, double scale) {
  const int out = shape.outputs(), m = shape.mixtures;
  std::vector<double> per_row(rows);
  const bool parallel = static_cast<double>(rows) * m * shape.dims > 2e4;
#pragma omp parallel if (parallel)
  {
    std::vector<double> scratch(2 * m + m * shape.sigma_values());
#pragma omp for schedule(static)
    for (int r = 0; r < rows; ++r) {
      const std::size_t o = static_cast<std::size_t>(r) * out;
      per_row[r] = frame_nll(shape, z + o, target + static_cast<std::size_t>(r) * shape.dims, dz ? dz + o : nullptr,
                             scale, scratch.data(), scratch.data() + m, scratch.data() + 2 * m);
    }
  }
  double total = 0;
  for (double v : per_row) total += v;
  return total;
}

template <typename T>
double mse_loss(const HeadShape& shape, const T* z, const T* target, int rows, T* dz, double scale) {
  const std::size_t n = static_cast<std::size_t>(rows) * shape.dims;
  double total = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double d = static_cast<double>(z[i]) - target[i];
    total += d * d;
    if (dz) dz[i] = static_cast<T>(scale * 2 * d / shape.dims);
  }
  return total / shape.dims;
}

template <typename T>
void point_prediction(const HeadShape& s, const T* z, int rows, T* out) {
  const int out_size = s.outputs(), m = s.mixtures, c = s.dims;
  for (int r = 0; r < rows; ++r) {
    const T* zr = z + static_cast<std::size_t>(r) * out_size;
    T* o = out + static_cast<std::size_t>(r) * c;
    if (s.kind == HeadKind::Mse) {
      std::copy(zr, zr + c, o);
      continue;
    }
    double zmax = zr[0], sum = 0;
    for (int k = 1; k < m; ++k) zmax = std::max<double>(zmax, zr[k]);
    for (int k = 0; k < m; ++k) sum += std::exp(zr[k] - zmax);
    const T* mu = zr + m + m * s.sigma_values();
    std::fill(o, o + c, T(0));
    for (int k = 0; k < m; ++k) {
      const T alpha = static_cast<T>(std::exp(zr[k] - zmax) / sum);
      for (int d = 0; d < c; ++d) o[d] += alpha * mu[k * c + d];
    }
  }
}

template <typename T>
void head_project_backward(const HeadShape& shape, const HeadWeights<const T>& w, const T* h, const T* dz, int rows,
                          HeadWeights<T>& grads, T* dh, bool bf16) {
  const int out = shape.outputs();
  gemm_in(bf16, true, false, out, shape.hidden, rows, T(1), dz, out, h, shape.hidden, T(1), grads.weight, shape.hidden);
  add_column_sums(dz, rows, out, grads.bias);
  if (dh) gemm_in(bf16, false, false, rows, shape.hidden, out, T(1), dz, out, w.weight, shape.hidden, T(0), dh, shape.hidden);
}

#define CHOR_INSTANTIATE_HEAD(T)                                                                            \
  template void head_project<T>(const HeadShape&, const HeadWeights<const T>&, const T*, int, T*, bool);            \
  template double mdn_nll<T>(const HeadShape&, const T*, const T*, int, T*, double);                        \
  template double mse_loss<T>(const HeadShape&, const T*, const T*, int, T*, double);                       \
  template void point_prediction<T>(const HeadShape&, const T*, int, T*);                                   \
  template void head_project_backward<T>(const HeadShape&, const HeadWeights<const T>&, const T*, const T*, int,    \
                                        HeadWeights<T>&, T*, bool);
CHOR_INSTANTIATE_HEAD(float)
CHOR_INSTANTIATE_HEAD(double)

}  // namespace chor::nn
