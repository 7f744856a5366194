#include "eval/frechet.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

namespace chor::eval {

void Samples::add(const std::vector<double>& v) {
  if (v.size() != dims) throw std::invalid_argument("Samples::add: a vector of the wrong length");
  values.insert(values.end(), v.begin(), v.end());
}

void Samples::append(const Samples& other) {
  if (other.dims != dims) throw std::invalid_argument("Samples::append: vectors of another length");
  values.insert(values.end(), other.values.begin(), other.values.end());
}

Gaussian fit_gaussian(const Samples& s) {
  const std::size_t n = s.count(), d = s.dims;
  if (n < 2) throw std::invalid_argument("fit_gaussian: a covariance needs two samples or more");
  Gaussian g{d, std::vector<double>(d, 0), std::vector<double>(d * d, 0)};
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t k = 0; k < d; ++k) g.mean[k] += s.row(i)[k];
  for (double& m : g.mean) m /= static_cast<double>(n);
  std::vector<double> centred(d);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t k = 0; k < d; ++k) centred[k] = s.row(i)[k] - g.mean[k];
    for (std::size_t a = 0; a < d; ++a)
      for (std::size_t b = a; b < d; ++b) g.cov[a * d + b] += centred[a] * centred[b];
  }
  for (std::size_t a = 0; a < d; ++a)
    for (std::size_t b = a; b < d; ++b) {
      g.cov[a * d + b] /= static_cast<double>(n - 1);
      g.cov[b * d + a] = g.cov[a * d + b];
    }
  return g;
}

namespace {

// One Jacobi rotation in the (p, q) plane that zeroes a[p][q] (Numerical
// Recipes' form: t = tan(phi) the smaller root of t^2 + 2 t theta - 1 = 0):
// a <- J^T a J, v <- v J.
void rotate(std::vector<double>& a, std::vector<double>* v, std::size_t n, std::size_t p, std::size_t q) {
  const double apq = a[p * n + q];
  const double theta = (a[q * n + q] - a[p * n + p]) / (2 * apq);
  const double t = (theta >= 0 ? 1.0 : -1.0) / (std::abs(theta) + std::sqrt(theta * theta + 1));
  const double c = 1 / std::sqrt(t * t + 1), s = t * c;
  for (std::size_t k = 0; k < n; ++k) {  // columns p and q
    const double kp = a[k * n + p], kq = a[k * n + q];
    a[k * n + p] = c * kp - s * kq;
    a[k * n + q] = s * kp + c * kq;
  }
  for (std::size_t k = 0; k < n; ++k) {  // rows p and q
    const double pk = a[p * n + k], qk = a[q * n + k];
    a[p * n + k] = c * pk - s * qk;
    a[q * n + k] = s * pk + c * qk;
  }
  a[p * n + q] = a[q * n + p] = 0;  // exactly, not to rounding
  if (v)
    for (std::size_t k = 0; k < n; ++k) {
      const double kp = (*v)[k * n + p], kq = (*v)[k * n + q];
      (*v)[k * n + p] = c * kp - s * kq;
      (*v)[k * n + q] = s * kp + c * kq;
    }
}

double off_diagonal_squares(const std::vector<double>& a, std::size_t n) {
  double sum = 0;
  for (std::size_t p = 0; p < n; ++p)
    for (std::size_t q = p + 1; q < n; ++q) sum += a[p * n + q] * a[p * n + q];
  return sum;
}

}  // namespace

std::vector<double> symmetric_eigen(std::vector<double> a, std::size_t n, std::vector<double>* vectors) {
  if (a.size() != n * n) throw std::invalid_argument("symmetric_eigen: the matrix is not n x n");
  std::vector<double> v;
  if (vectors) {
    v.assign(n * n, 0);
    for (std::size_t i = 0; i < n; ++i) v[i * n + i] = 1;
  }
  double total = 0;
  for (double x : a) total += x * x;
  // Cyclic sweeps converge quadratically; 50 is far more than the 6-10 a
  // 72 x 72 covariance takes, a bound against a matrix of NaNs.
  for (int sweep = 0; sweep < 50; ++sweep) {
    if (off_diagonal_squares(a, n) <= 1e-30 * total) break;
    for (std::size_t p = 0; p < n; ++p)
      for (std::size_t q = p + 1; q < n; ++q)
        if (a[p * n + q] != 0) rotate(a, vectors ? &v : nullptr, n, p, q);
  }
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t i, std::size_t j) { return a[i * n + i] < a[j * n + j]; });
  std::vector<double> values(n);
  for (std::size_t i = 0; i < n; ++i) values[i] = a[order[i] * n + order[i]];
  if (vectors) {
    vectors->assign(n * n, 0);
    for (std::size_t col = 0; col < n; ++col)
      for (std::size_t k = 0; k < n; ++k) (*vectors)[k * n + col] = v[k * n + order[col]];
  }
  return values;
}

double trace_sqrt_product(const std::vector<double>& c1, const std::vector<double>& c2, std::size_t n) {
  if (c1.size() != n * n || c2.size() != n * n) throw std::invalid_argument("trace_sqrt_product: not n x n");
  std::vector<double> v;
  const std::vector<double> lambda = symmetric_eigen(c1, n, &v);
  // S = V diag(sqrt(lambda)) V^T, the symmetric square root of C1.
  std::vector<double> s(n * n, 0);
  for (std::size_t k = 0; k < n; ++k) {
    const double root = std::sqrt(std::max(0.0, lambda[k]));
    if (root == 0) continue;
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = 0; j < n; ++j) s[i * n + j] += root * v[i * n + k] * v[j * n + k];
  }
  // M = S C2 S, symmetrized against rounding.
  std::vector<double> sc(n * n, 0), m(n * n, 0);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t k = 0; k < n; ++k)
      for (std::size_t j = 0; j < n; ++j) sc[i * n + j] += s[i * n + k] * c2[k * n + j];
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t k = 0; k < n; ++k)
      for (std::size_t j = 0; j < n; ++j) m[i * n + j] += sc[i * n + k] * s[k * n + j];
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) m[i * n + j] = m[j * n + i] = 0.5 * (m[i * n + j] + m[j * n + i]);
  double trace = 0;
  for (double mu : symmetric_eigen(std::move(m), n)) trace += std::sqrt(std::max(0.0, mu));
  return trace;
}

double frechet_distance(const Gaussian& a, const Gaussian& b) {
  if (a.dims != b.dims) throw std::invalid_argument("frechet_distance: Gaussians of different dimensions");
  const std::size_t n = a.dims;
  double d = 0;
  for (std::size_t k = 0; k < n; ++k) d += (a.mean[k] - b.mean[k]) * (a.mean[k] - b.mean[k]);
  for (std::size_t k = 0; k < n; ++k) d += a.cov[k * n + k] + b.cov[k * n + k];
  d -= 2 * trace_sqrt_product(a.cov, b.cov, n);
  return std::max(0.0, d);
}

}  // namespace chor::eval
