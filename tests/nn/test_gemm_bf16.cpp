// The bfloat16 GEMM against a double-precision product of the same bf16-
// rounded operands (what it must compute, to float32's summation error) and
// against the float32 product (what rounding to bf16 costs), on shapes that
// cut every tile edge, every transpose, leading dimensions wider than the
// matrices, alpha and beta.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include <gtest/gtest.h>
#include <omp.h>

#include "nn/blas.hpp"
#include "nn/gemm_bf16.hpp"

namespace chor::nn {
namespace {

// bf16 round to nearest even, written out again here: the test's own reading of the format.
float rounded(float v) {
  std::uint32_t bits;
  std::memcpy(&bits, &v, sizeof bits);
  const std::uint32_t lsb = (bits >> 16) & 1;
  bits = (bits + 0x7FFF + lsb) & 0xFFFF0000u;
  std::memcpy(&v, &bits, sizeof v);
  return v;
}

struct Shape {
  int M, N, K;
  bool trans_a, trans_b;
};

struct Product {
  std::vector<float> A, B, C;
  int lda, ldb, ldc;
};

// Operands stored as the transposes say, each leading dimension 3 wider than it must be.
Product operands(const Shape& s, std::mt19937& rng) {
  std::normal_distribution<float> normal(0.0f, 1.0f);
  Product p;
  const int a_rows = s.trans_a ? s.K : s.M, a_cols = s.trans_a ? s.M : s.K;
  const int b_rows = s.trans_b ? s.N : s.K, b_cols = s.trans_b ? s.K : s.N;
  p.lda = a_cols + 3, p.ldb = b_cols + 3, p.ldc = s.N + 3;
  p.A.resize(static_cast<std::size_t>(a_rows) * p.lda);
  p.B.resize(static_cast<std::size_t>(b_rows) * p.ldb);
  p.C.resize(static_cast<std::size_t>(s.M) * p.ldc);
  for (float& v : p.A) v = normal(rng);
  for (float& v : p.B) v = normal(rng);
  for (float& v : p.C) v = normal(rng);
  return p;
}

float op(const std::vector<float>& X, int ld, bool trans, int r, int k) {
  return trans ? X[static_cast<std::size_t>(k) * ld + r] : X[static_cast<std::size_t>(r) * ld + k];
}

// alpha * op(A) op(B) + beta * C in double, the operands rounded to bf16 or not; and sum |a||b| beside it.
void reference(const Shape& s, const Product& p, float alpha, float beta, bool round, std::vector<double>& want,
               std::vector<double>& magnitude) {
  want.assign(static_cast<std::size_t>(s.M) * s.N, 0.0);
  magnitude.assign(want.size(), 0.0);
  for (int m = 0; m < s.M; ++m)
    for (int n = 0; n < s.N; ++n) {
      double sum = 0, size = 0;
      for (int k = 0; k < s.K; ++k) {
        float a = op(p.A, p.lda, s.trans_a, m, k), b = op(p.B, p.ldb, !s.trans_b, n, k);
        if (round) a = rounded(a), b = rounded(b);
        sum += static_cast<double>(a) * b;
        size += std::fabs(static_cast<double>(a) * b);
      }
      const double c = beta == 0.0f ? 0.0 : beta * static_cast<double>(p.C[static_cast<std::size_t>(m) * p.ldc + n]);
      want[static_cast<std::size_t>(m) * s.N + n] = alpha * sum + c;
      magnitude[static_cast<std::size_t>(m) * s.N + n] = std::fabs(alpha) * size + std::fabs(c);
    }
}

// The largest |got - want| / (sum |a||b| + |beta c|) over C, and that C's padding is untouched.
double worst_error(const Shape& s, const Product& before, const std::vector<float>& got, const std::vector<double>& want,
                   const std::vector<double>& magnitude) {
  double worst = 0;
  for (int m = 0; m < s.M; ++m) {
    for (int n = 0; n < s.N; ++n) {
      const std::size_t i = static_cast<std::size_t>(m) * s.N + n;
      worst = std::max(worst, std::fabs(got[static_cast<std::size_t>(m) * before.ldc + n] - want[i]) /
                                  std::max(magnitude[i], 1e-30));
    }
    for (int n = s.N; n < before.ldc && m + 1 < s.M; ++n)
      EXPECT_EQ(got[static_cast<std::size_t>(m) * before.ldc + n], before.C[static_cast<std::size_t>(m) * before.ldc + n])
          << "row " << m << " column " << n << " is past N";
  }
  return worst;
}

const Shape kShapes[] = {
    {1, 1, 1, false, false},     {13, 33, 7, false, false},  {25, 65, 130, true, false},
    {100, 40, 75, false, true},  {37, 17, 3, true, true},    {64, 96, 1024, true, false},
    {12, 32, 2, false, false},   {150, 300, 33, false, true}, {5, 200, 64, true, true},
};

TEST(GemmBf16, ComputesTheProductOfItsBf16RoundedOperandsInFloat32) {
  if (!gemm_bf16_available()) GTEST_SKIP() << "this CPU has no AVX512_BF16: chor train --bf16 refuses to run";
  std::mt19937 rng(7);
  for (const Shape& s : kShapes)
    for (const auto& [alpha, beta] : {std::pair{1.0f, 0.0f}, {0.5f, 1.0f}, {-2.0f, 0.25f}}) {
      const Product p = operands(s, rng);
      std::vector<float> got = p.C;
      gemm_bf16(s.trans_a, s.trans_b, s.M, s.N, s.K, alpha, p.A.data(), p.lda, p.B.data(), p.ldb, beta, got.data(),
                p.ldc);
      std::vector<double> want, magnitude;
      reference(s, p, alpha, beta, true, want, magnitude);
      const double exact = worst_error(s, p, got, want, magnitude);
      reference(s, p, alpha, beta, false, want, magnitude);
      const double against_f32 = worst_error(s, p, got, want, magnitude);
      SCOPED_TRACE(testing::Message() << s.M << "x" << s.N << "x" << s.K << " trans " << s.trans_a << s.trans_b
                                      << " alpha " << alpha << " beta " << beta);
      // float32 sums of K bf16 products: a few float32 ulps of sum |a||b|.
      EXPECT_LT(exact, 1e-6 * std::sqrt(static_cast<double>(s.K)) + 2e-7);
      // bf16 keeps 8 significant bits: each operand within 2^-8 of itself, a product within 2^-7.
      EXPECT_LT(against_f32, std::ldexp(1.0, -7) + 1e-6);
    }
}

TEST(GemmBf16, BetaZeroDoesNotReadC) {
  if (!gemm_bf16_available()) GTEST_SKIP() << "this CPU has no AVX512_BF16: chor train --bf16 refuses to run";
  std::mt19937 rng(3);
  const Shape s{30, 50, 20, false, false};
  Product p = operands(s, rng);
  std::vector<float> nan(p.C.size(), std::numeric_limits<float>::quiet_NaN());
  gemm_bf16(false, false, s.M, s.N, s.K, 1.0f, p.A.data(), p.lda, p.B.data(), p.ldb, 0.0f, nan.data(), p.ldc);
  for (int m = 0; m < s.M; ++m)
    for (int n = 0; n < s.N; ++n) ASSERT_TRUE(std::isfinite(nan[static_cast<std::size_t>(m) * p.ldc + n])) << m << "," << n;
}

TEST(GemmBf16, OneThreadAndTwoGiveTheSameBits) {
  if (!gemm_bf16_available()) GTEST_SKIP() << "this CPU has no AVX512_BF16: chor train --bf16 refuses to run";
  std::mt19937 rng(5);
  const Shape s{200, 170, 300, true, false};
  const Product p = operands(s, rng);
  std::vector<float> one = p.C, two = p.C;
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  gemm_bf16(s.trans_a, s.trans_b, s.M, s.N, s.K, 1.0f, p.A.data(), p.lda, p.B.data(), p.ldb, 0.5f, one.data(), p.ldc);
  omp_set_num_threads(2);
  gemm_bf16(s.trans_a, s.trans_b, s.M, s.N, s.K, 1.0f, p.A.data(), p.lda, p.B.data(), p.ldb, 0.5f, two.data(), p.ldc);
  omp_set_num_threads(threads);
  EXPECT_EQ(one, two);
}

TEST(GemmBf16, KeepsANaNANaN) {
  if (!gemm_bf16_available()) GTEST_SKIP() << "this CPU has no AVX512_BF16: chor train --bf16 refuses to run";
  std::vector<float> a = {1.0f, std::numeric_limits<float>::quiet_NaN()}, b = {1.0f, 1.0f}, c = {0.0f};
  gemm_bf16(false, false, 1, 1, 2, 1.0f, a.data(), 2, b.data(), 1, 0.0f, c.data(), 1);
  EXPECT_TRUE(std::isnan(c[0]));  // rounding a NaN's bits naively gives an infinity, or a finite number
}

}  // namespace
}  // namespace chor::nn
