// The AVX-512 time loops against the double-precision BLAS path: the same
// layer, forward and backward, on shapes that exercise every tile edge (row
// counts not a multiple of the tiles, an odd number of 16-unit blocks, one
// and two threads) and saturated gates.
#include <cmath>
#include <random>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <omp.h>

#include "nn/lstm.hpp"
#include "test_util.hpp"
#include "nn/lstm_kernels.hpp"
#include "nn/model.hpp"
#include "nn/packed_model.hpp"

namespace chor::nn {
namespace {

struct Case {
  int input, hidden, batch, steps;
  double weight_scale;
  double tolerance = 1e-5;  // normwise, against double precision
};

// |a - b| / |b| over the whole array.
double normwise(const std::vector<float>& a, const std::vector<double>& b) {
  double num = 0, den = 0;
  for (std::size_t i = 0; i < b.size(); ++i) {
    num += (a[i] - b[i]) * (a[i] - b[i]);
    den += b[i] * b[i];
  }
  return std::sqrt(num / std::max(den, 1e-300));
}

template <typename T>
std::vector<T> cast(const std::vector<double>& v) {
  return std::vector<T>(v.begin(), v.end());
}

// Runs one layer forward and backward in T; returns outputs, final state,
// parameter gradients, dx, dh0, dc0 concatenated in that order.
template <typename T>
std::vector<T> run_layer(const Case& k, const std::vector<double>& params64, const std::vector<double>& x64,
                         const std::vector<double>& state64, const std::vector<double>& dy64) {
  const LstmShape shape{k.input, k.hidden};
  std::vector<T> params = cast<T>(params64), x = cast<T>(x64), dy = cast<T>(dy64), state = cast<T>(state64);
  const std::size_t frame = static_cast<std::size_t>(k.batch) * k.hidden;
  const T* h0 = state.data();
  const T* c0 = state.data() + frame;
  const LstmWeights<const T> w = shape.weights(std::as_const(params).data());
  std::vector<T> packed;
  if constexpr (std::is_same_v<T, float>) {
    packed.resize(kernels::packed_size(k.hidden));
    kernels::pack_recurrent(w.w_hh, k.hidden, packed.data());
  }
  LstmActivations<T> acts;
  lstm_forward(shape, w, x.data(), k.steps, k.batch, h0, c0, acts, packed.empty() ? nullptr : packed.data());
  std::vector<T> grads(shape.parameters(), T(0)), dx(x.size()), dh0(frame), dc0(frame);
  LstmWeights<T> g = shape.weights(grads.data());
  LstmBackwardScratch<T> scratch;
  // The final state's gradients are those of a loss on h_T and c_T too.
  const T* dh_last = dy.data() + k.steps * frame;
  const T* dc_last = dh_last + frame;
  lstm_backward(shape, w, x.data(), acts, dy.data(), dh_last, dc_last, g, dx.data(), dh0.data(), dc0.data(), scratch,
                packed.empty() ? nullptr : packed.data());
  std::vector<T> out(acts.outputs(), acts.outputs() + k.steps * frame);
  out.insert(out.end(), acts.last_cell(), acts.last_cell() + frame);
  for (const std::vector<T>* v : {&grads, &dx, &dh0, &dc0}) out.insert(out.end(), v->begin(), v->end());
  return out;
}

void check_case(const Case& k) {
  std::mt19937_64 rng(k.hidden * 1000 + k.batch);
  auto random = [&](std::size_t n, double scale) {
    std::uniform_real_distribution<double> u(-scale, scale);
    std::vector<double> v(n);
    for (double& e : v) e = u(rng);
    return v;
  };
  const LstmShape shape{k.input, k.hidden};
  const std::size_t frame = static_cast<std::size_t>(k.batch) * k.hidden;
  const std::vector<double> params = random(shape.parameters(), k.weight_scale / std::sqrt(double(k.hidden)));
  const std::vector<double> x = random(static_cast<std::size_t>(k.steps) * k.batch * k.input, 1.0);
  const std::vector<double> state = random(2 * frame, 0.5);
  const std::vector<double> dy = random((k.steps + 2) * frame, 1.0);
  const std::vector<double> reference = run_layer<double>(k, params, x, state, dy);
  ASSERT_TRUE(kernels::applies(k.hidden));
  const std::vector<float> fast = run_layer<float>(k, params, x, state, dy);
  kernels::set_enabled(false);
  const std::vector<float> blas = run_layer<float>(k, params, x, state, dy);
  kernels::set_enabled(true);
  for (float v : fast) ASSERT_TRUE(std::isfinite(v));
  const double err_fast = normwise(fast, reference), err_blas = normwise(blas, reference);
  std::printf("  H %4d B %2d T %d scale %.0f: normwise error AVX-512 %.1e, BLAS float %.1e\n", k.hidden, k.batch,
              k.steps, k.weight_scale, err_fast, err_blas);
  // float32 rounding over a few steps: both paths sit near 1e-7; allow 10x the BLAS path's.
  EXPECT_LT(err_fast, k.tolerance);
  EXPECT_LT(err_fast, std::max(10 * err_blas, 1e-6));
}

// A two-layer model with PyTorch's initialization.
struct SmallModel {
  ModelLayout layout;
  std::vector<float> params;
};
SmallModel small_model(int input, int hidden, int mixtures, std::uint64_t seed, int condition = 0,
                       bool delta = false) {
  ModelConfig config;
  config.input = input;
  config.hidden = hidden;
  config.layers = 2;
  config.mixtures = mixtures;
  config.condition = condition;
  config.delta = delta;
  SmallModel m{make_layout(config), {}};
  init_parameters(m.layout, seed, m.params);
  return m;
}

using test::normal_values;

class LstmKernels : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!kernels::available()) GTEST_SKIP() << "this CPU has no AVX-512";
  }
};

TEST_F(LstmKernels, MatchDoublePrecisionOnRaggedTiles) {
  check_case({5, 32, 7, 5, 1.0});   // forward row tiles 6 + 1, backward 7
  check_case({4, 48, 13, 4, 1.0});  // three 16-unit blocks: a 32 strip and a 16 strip; rows 12 + 1
  check_case({3, 16, 1, 3, 1.0});   // one stream, one block
}

// Sets the OpenMP threads for a scope and restores the previous count after it.
class ScopedOmpThreads {
 public:
  explicit ScopedOmpThreads(int threads) : previous_(omp_get_max_threads()) { omp_set_num_threads(threads); }
  ~ScopedOmpThreads() { omp_set_num_threads(previous_); }
  ScopedOmpThreads(const ScopedOmpThreads&) = delete;
  ScopedOmpThreads& operator=(const ScopedOmpThreads&) = delete;

 private:
  int previous_;
};

// The threads a parallel region of `threads` actually gets (OMP_THREAD_LIMIT
// or OMP_DYNAMIC may give fewer).
int team_size(int threads) {
  int team = 0;
#pragma omp parallel num_threads(threads)
  {
#pragma omp single
    team = omp_get_num_threads();
  }
  return team;
}

TEST_F(LstmKernels, MatchDoublePrecisionWithTwoThreads) {
  const ScopedOmpThreads two(2);
  ASSERT_EQ(omp_get_max_threads(), 2);
  if (team_size(2) < 2) GTEST_SKIP() << "OpenMP gives this process one thread: the two-thread kernels cannot run";
  // 8 B H^2 = 8.4 MFLOP a step, over the kernels' one-thread threshold of
  // 0.1 MFLOP, and 16 blocks of units: both threads get a slice.
  check_case({75, 256, 16, 3, 1.0});
  EXPECT_EQ(omp_get_max_threads(), 2) << "still two threads after the kernels ran";
}

TEST_F(LstmKernels, SaturatedGatesStayFinite) {
  // Pre-activations in the hundreds: exp would overflow without the clamp.
  // Saturated gates make the layer ill-conditioned: float32 itself (the BLAS
  // path too) lands ~2e-3 from double, so only the ratio to it is tight.
  check_case({5, 32, 6, 4, 200.0, 1e-2});
}

TEST_F(LstmKernels, ModelLossMatchesBlasPath) {
  auto [layout, params] = small_model(6, 32, 3, 3);
  const int steps = 6, batch = 5;
  const std::vector<float> x = normal_values(static_cast<std::size_t>(steps + 1) * batch * 6, 5);
  ModelWorkspace<float> ws;
  std::vector<float> g_fast(params.size(), 0.f), g_blas(params.size(), 0.f);
  const double fast = model_loss(layout, params.data(), x.data(), steps, batch, ws, g_fast.data());
  kernels::set_enabled(false);
  ModelWorkspace<float> ws_blas;
  const double blas = model_loss(layout, params.data(), x.data(), steps, batch, ws_blas, g_blas.data());
  kernels::set_enabled(true);
  EXPECT_NEAR(fast, blas, 1e-5 * std::abs(blas));
  const std::vector<double> reference(g_blas.begin(), g_blas.end());
  EXPECT_LT(normwise(g_fast, reference), 1e-5);
  // Changed weights are repacked: a second call sees them.
  for (float& p : params) p *= 0.5f;
  const double halved = model_loss(layout, params.data(), x.data(), steps, batch, ws, static_cast<float*>(nullptr));
  kernels::set_enabled(false);
  const double halved_blas = model_loss(layout, params.data(), x.data(), steps, batch, ws_blas, static_cast<float*>(nullptr));
  kernels::set_enabled(true);
  EXPECT_NEAR(halved, halved_blas, 1e-5 * std::abs(halved_blas));
  EXPECT_GT(std::abs(halved - fast), 1e-3);
}

// Generation's path: single steps on a PackedModel, where the kernel reads
// W_ih itself, against the BLAS path over the same steps and one window.
TEST_F(LstmKernels, SingleStepsReadingInputWeightsMatchBlasPath) {
  const auto [layout, params] = small_model(7, 48, 2, 4);  // 7 inputs: not a multiple of anything
  const int steps = 5;
  for (int batch : {1, 3}) {
    const std::size_t frame = static_cast<std::size_t>(batch) * 7;
    const std::vector<float> x = normal_values(steps * frame, 6 + batch);
    auto run_steps = [&](bool packed_model) {
      const PackedModel packed(layout, params.data());
      EXPECT_EQ(packed.on_kernels(), kernels::available());
      EXPECT_EQ(packed.input(0) != nullptr, kernels::available()) << "W_ih is packed for the kernels";
      ModelWorkspace<float> ws;
      RecurrentState<float> state;
      std::vector<float> z;
      for (int t = 0; t < steps; ++t) {
        if (packed_model) model_forward(packed, x.data() + t * frame, 1, batch, ws, &state);
        else model_forward(layout, params.data(), x.data() + t * frame, 1, batch, ws, &state);
        z.insert(z.end(), ws.z.begin(), ws.z.end());
      }
      return z;
    };
    const std::vector<float> fast = run_steps(true);
    kernels::set_enabled(false);
    const std::vector<float> blas = run_steps(false);
    const std::vector<float> packed_blas = run_steps(true);  // a PackedModel without the kernels reads the parameters
    ModelWorkspace<float> ws;
    model_forward(layout, params.data(), x.data(), steps, batch, ws, static_cast<RecurrentState<float>*>(nullptr));
    kernels::set_enabled(true);
    const std::vector<double> reference(blas.begin(), blas.end());
    ASSERT_EQ(fast.size(), blas.size());
    EXPECT_LT(normwise(fast, reference), 1e-6) << "batch " << batch;
    EXPECT_LT(normwise(ws.z, reference), 1e-6) << "batch " << batch;
    EXPECT_TRUE(packed_blas == blas) << "batch " << batch;
  }
}

// Validation's loss on a PackedModel is the training pass's, for windows and
// for the single steps that run every layer in one region, on the kernels and
// off them.
TEST_F(LstmKernels, PackedLossIsTheTrainingPassLoss) {
  const auto [layout, params] = small_model(6, 32, 3, 3);
  for (bool kernels_on : {true, false}) {
    kernels::set_enabled(kernels_on);
    const PackedModel packed(layout, params.data());
    for (int steps : {1, 6}) {
      const int batch = 4;
      const std::vector<float> x = normal_values(static_cast<std::size_t>(steps + 1) * batch * 6, 11 + steps);
      ModelWorkspace<float> a, b;
      RecurrentState<float> sa, sb;
      const double trained = model_loss(layout, params.data(), x.data(), steps, batch, a, static_cast<float*>(nullptr), &sa);
      const double validated = model_loss(packed, x.data(), steps, batch, b, &sb);
      EXPECT_NEAR(validated, trained, 1e-6 * std::abs(trained)) << steps << " steps, kernels " << kernels_on;
      ASSERT_EQ(sa.h.size(), sb.h.size());
      for (std::size_t l = 0; l < sa.h.size(); ++l) {
        const std::vector<double> h(sa.h[l].begin(), sa.h[l].end()), c(sa.c[l].begin(), sa.c[l].end());
        EXPECT_LT(normwise(sb.h[l], h), 1e-6) << "layer " << l << ", " << steps << " steps";
        EXPECT_LT(normwise(sb.c[l], c), 1e-6) << "layer " << l << ", " << steps << " steps";
      }
    }
  }
  kernels::set_enabled(true);
}

// bfloat16 products: about three significant digits a product, float32 sums,
// so the head's outputs land within ~1 % of float32's but not on them.
TEST_F(LstmKernels, Bfloat16ProductsStayNearFloat32) {
  if (!kernels::bf16_available()) GTEST_SKIP() << "this CPU has no AVX512_BF16";
  const auto [layout, params] = small_model(75, 64, 4, 8);
  const int steps = 6, batch = 3;
  const std::vector<float> x = normal_values(static_cast<std::size_t>(steps) * batch * 75, 9);
  const PackedModel bf16(layout, params.data(), Precision::BFloat16);
  ASSERT_EQ(bf16.precision(), Precision::BFloat16);
  ModelWorkspace<float> f32, b16;
  model_forward(layout, params.data(), x.data(), steps, batch, f32, static_cast<RecurrentState<float>*>(nullptr));
  model_forward(bf16, x.data(), steps, batch, b16, nullptr);
  const std::vector<double> reference(f32.z.begin(), f32.z.end());
  const double err = normwise(b16.z, reference);
  std::printf("  bf16 head outputs: normwise %.1e from float32\n", err);
  EXPECT_GT(err, 1e-5);  // it did round
  EXPECT_LT(err, 1e-2);
}

// ---------------------------------------------------------------- a model reading a condition

// The partner model's real shape: 75 own values and the leader's 75 read
// beside them, layer 0's W_ih [4H, 150] (150: no multiple of 16). Training's
// pass on the kernels and on the BLAS in float against double, loss and
// every gradient, for an absolute and a delta target.
TEST_F(LstmKernels, ConditionedModelLossMatchesDoubleAndBlasPaths) {
  for (bool delta : {false, true}) {
    const auto [layout, params] = small_model(75, 32, 3, 12, 75, delta);
    ASSERT_EQ(layout.lstm[0].input, 150);
    const int steps = 5, batch = 3;
    const std::vector<float> x = normal_values(static_cast<std::size_t>(steps + 1) * batch * 150, 13);
    auto loss_and_grads = [&](auto zero) {
      using T = decltype(zero);
      const std::vector<T> p(params.begin(), params.end()), window(x.begin(), x.end());
      std::vector<T> grads(p.size(), T(0));
      ModelWorkspace<T> ws;
      const double loss = model_loss(layout, p.data(), window.data(), steps, batch, ws, grads.data());
      grads.push_back(static_cast<T>(loss));
      return grads;
    };
    std::vector<double> reference = loss_and_grads(0.0);
    std::vector<float> fast = loss_and_grads(0.0f);
    kernels::set_enabled(false);
    std::vector<float> blas = loss_and_grads(0.0f);
    kernels::set_enabled(true);
    EXPECT_NEAR(fast.back(), reference.back(), 1e-5 * std::abs(reference.back())) << "delta " << delta;
    EXPECT_NEAR(blas.back(), reference.back(), 1e-5 * std::abs(reference.back())) << "delta " << delta;
    for (auto* v : {&fast, &blas}) v->pop_back();  // the gradients alone
    reference.pop_back();
    const double err_fast = normwise(fast, reference), err_blas = normwise(blas, reference);
    std::printf("  condition 75, delta %d: normwise error of the gradients AVX-512 %.1e, BLAS float %.1e\n", delta,
                err_fast, err_blas);
    EXPECT_LT(err_fast, 1e-5) << "delta " << delta;
    EXPECT_LT(err_blas, 1e-5) << "delta " << delta;
  }
}

// The head's outputs of single steps on a PackedModel of that shape (the
// kernel reading W_ih 150 wide, the stack and the head in one region),
// normwise from one window over the same frames in double.
double conditioned_single_steps_error(Precision precision) {
  const auto [layout, params] = small_model(75, 48, 2, 14, 75);
  const int steps = 4, batch = 3;
  const std::size_t frame = static_cast<std::size_t>(batch) * 150;
  const std::vector<float> x = normal_values(steps * frame, 15);
  const PackedModel packed(layout, params.data(), precision);
  EXPECT_EQ(packed.precision(), precision);
  EXPECT_TRUE(packed.on_kernels());
  ModelWorkspace<float> ws;
  RecurrentState<float> state;
  std::vector<float> z;
  for (int t = 0; t < steps; ++t) {
    model_forward(packed, x.data() + t * frame, 1, batch, ws, &state);
    z.insert(z.end(), ws.z.begin(), ws.z.end());
  }
  const std::vector<double> p(params.begin(), params.end()), window(x.begin(), x.end());
  ModelWorkspace<double> reference;
  model_forward<double>(layout, p.data(), window.data(), steps, batch, reference, nullptr);
  EXPECT_EQ(z.size(), reference.z.size());
  const double err = normwise(z, reference.z);
  std::printf("  condition 75, %s single steps: normwise %.1e from the window in double\n",
              precision_name(precision).c_str(), err);
  return err;
}

TEST_F(LstmKernels, ConditionedSingleStepsMatchTheWindowInDouble) {
  EXPECT_LT(conditioned_single_steps_error(Precision::Float32), 1e-5);
}

TEST_F(LstmKernels, ConditionedSingleStepsInBfloat16StayNearDouble) {
  if (!kernels::bf16_available()) GTEST_SKIP() << "this CPU has no AVX512_BF16";
  const double err = conditioned_single_steps_error(Precision::BFloat16);
  EXPECT_GT(err, 1e-5);  // it did round
  EXPECT_LT(err, 1e-2);
}

}  // namespace
}  // namespace chor::nn
