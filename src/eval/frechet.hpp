// Gaussians fitted to feature vectors, and the Fréchet distance between two
// of them: the "FID" of AIST++ (Li et al. 2021) on motion features,
//
//   FD(N(m1, C1), N(m2, C2)) = |m1 - m2|^2 + tr(C1) + tr(C2) - 2 tr((C1 C2)^(1/2)).
//
// C1 C2 is not symmetric, but it has the eigenvalues of S C2 S with
// S = C1^(1/2) (similar matrices: S^-1 (S C2 S) S = C1 C2 when S is
// invertible, and by continuity otherwise), which is symmetric and positive
// semi-definite. So tr((C1 C2)^(1/2)) = sum of sqrt(eig(S C2 S)): two
// symmetric eigen-decompositions, done here by cyclic Jacobi rotations in
// double. The feature vectors are short (72 and 32 values), so O(n^3) per
// sweep is microseconds, and no LAPACK is needed (CHOR_BLAS may name a BLAS
// without one).
#pragma once
#include <cstddef>
#include <vector>

namespace chor::eval {

// count feature vectors of dims values each, row after row.
struct Samples {
  std::size_t dims = 0;
  std::vector<double> values;  // [count, dims]
  explicit Samples(std::size_t d = 0) : dims(d) {}
  std::size_t count() const { return dims ? values.size() / dims : 0; }
  const double* row(std::size_t i) const { return values.data() + i * dims; }
  void add(const std::vector<double>& v);  // std::invalid_argument unless v has dims values
  void append(const Samples& other);       // the same
};

struct Gaussian {
  std::size_t dims = 0;
  std::vector<double> mean;  // [dims]
  std::vector<double> cov;   // [dims, dims], symmetric
};
// Mean and unbiased covariance (divided by count - 1, as numpy's np.cov,
// which AIST++ uses). std::invalid_argument with fewer than two samples.
Gaussian fit_gaussian(const Samples& samples);

// Eigenvalues (ascending) of the symmetric n x n matrix a (row-major), and,
// if vectors is not null, the eigenvectors as its columns ([n, n] row-major).
std::vector<double> symmetric_eigen(std::vector<double> a, std::size_t n, std::vector<double>* vectors = nullptr);

// tr((C1 C2)^(1/2)) for symmetric positive semi-definite n x n C1, C2
// (eigenvalues below 0, from rounding, count as 0).
double trace_sqrt_product(const std::vector<double>& c1, const std::vector<double>& c2, std::size_t n);

// The formula above; rounding can take it a hair below 0, which is returned as 0.
double frechet_distance(const Gaussian& a, const Gaussian& b);

}  // namespace chor::eval
