// Mixed-precision training passes (issue 35): model_loss with every big product
// in bfloat16 against the same pass in float32 and in double, loss and every
// gradient tensor; the bf16 backward time loop against the float32 one; and a
// pass that gives the same bits on one thread and on two.
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <omp.h>

#include "nn/lstm.hpp"
#include "test_util.hpp"
#include "nn/lstm_kernels.hpp"
#include "nn/model.hpp"

namespace chor::nn {
namespace {

using test::normal_values;

template <typename A, typename B>
double normwise(const A* a, const B* b, std::size_t n) {
  double num = 0, den = 0;
  for (std::size_t i = 0; i < n; ++i) {
    num += (static_cast<double>(a[i]) - b[i]) * (static_cast<double>(a[i]) - b[i]);
    den += static_cast<double>(b[i]) * b[i];
  }
  return std::sqrt(num / std::max(den, 1e-300));
}

struct Pass {
  double loss = 0;
  std::vector<double> grads;
};

// model_loss on x with gradients, in T, the products in bf16 or not.
template <typename T>
Pass pass(const ModelLayout& layout, const std::vector<float>& params, const std::vector<float>& x, int steps, int batch,
          bool bf16) {
  const std::vector<T> p(params.begin(), params.end()), window(x.begin(), x.end());
  std::vector<T> grads(p.size(), T(0));
  ModelWorkspace<T> ws;
  ws.bf16 = bf16;
  Pass out;
  out.loss = model_loss(layout, p.data(), window.data(), steps, batch, ws, grads.data());
  out.grads.assign(grads.begin(), grads.end());
  return out;
}

ModelLayout layout_of(int input, int hidden, int layers, int mixtures, int condition = 0) {
  ModelConfig config;
  config.input = input;
  config.hidden = hidden;
  config.layers = layers;
  config.mixtures = mixtures;
  config.condition = condition;
  return make_layout(config);
}

// Shapes that cut the kernels' edges: 75 inputs (odd: a padded pair), 150 (a partner's), H = 48 (an odd
// number of 16-unit blocks: the backward loop's lone last block), batches of 1, 5 and 13 rows.
struct Shape {
  int input, hidden, layers, mixtures, condition, steps, batch;
};
const Shape kShapes[] = {{75, 64, 3, 8, 0, 6, 5}, {75, 48, 2, 4, 75, 5, 13}, {6, 32, 2, 3, 0, 4, 1}};

TEST(Bf16Training, LossAndEveryGradientStayNearDoubles) {
  if (!bf16_training_available(layout_of(75, 64, 2, 4).config)) GTEST_SKIP() << "this CPU has no AVX512_BF16";
  for (const Shape& s : kShapes) {
    const ModelLayout layout = layout_of(s.input, s.hidden, s.layers, s.mixtures, s.condition);
    std::vector<float> params;
    init_parameters(layout, 3, params);
    const int width = s.input + s.condition;
    const std::vector<float> x = normal_values(static_cast<std::size_t>(s.steps + 1) * s.batch * width, 17);
    const Pass exact = pass<double>(layout, params, x, s.steps, s.batch, false);
    const Pass f32 = pass<float>(layout, params, x, s.steps, s.batch, false);
    const Pass b16 = pass<float>(layout, params, x, s.steps, s.batch, true);
    SCOPED_TRACE(testing::Message() << "input " << width << ", H " << s.hidden << ", batch " << s.batch);
    // The loss: bf16 operands (8 significant bits) in float32 sums; measured 1.6e-6 to 1.4e-5 relative.
    EXPECT_NEAR(b16.loss, exact.loss, 1e-3 * std::abs(exact.loss));
    EXPECT_NE(b16.loss, f32.loss) << "the bfloat16 pass ran";
    std::printf("  input %d, H %d, batch %d: loss bf16 %.5f, float32 %.5f, double %.5f\n", width, s.hidden, s.batch,
                b16.loss, f32.loss, exact.loss);
    // Every tensor's gradient, normwise: bf16 a few parts in a thousand where float32 is parts in a million.
    for (const TensorInfo& t : layout.tensors) {
      const double err = normwise(b16.grads.data() + t.offset, exact.grads.data() + t.offset, t.size);
      const double err32 = normwise(f32.grads.data() + t.offset, exact.grads.data() + t.offset, t.size);
      std::printf("    %-26s bf16 %.1e  float32 %.1e\n", t.name.c_str(), err, err32);
      EXPECT_LT(err, 1e-2) << t.name;  // measured 0.4e-3 to 7e-3
      EXPECT_GT(err, err32) << t.name << ": the bf16 products rounded";
    }
  }
}

TEST(Bf16Training, OneThreadAndTwoGiveTheSameBits) {
  if (!bf16_training_available(layout_of(75, 64, 2, 4).config)) GTEST_SKIP() << "this CPU has no AVX512_BF16";
  const ModelLayout layout = layout_of(75, 64, 2, 4);
  std::vector<float> params;
  init_parameters(layout, 5, params);
  const std::vector<float> x = normal_values(static_cast<std::size_t>(9) * 7 * 75, 2);
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  const Pass one = pass<float>(layout, params, x, 8, 7, true);
  omp_set_num_threads(2);
  const Pass two = pass<float>(layout, params, x, 8, 7, true);
  omp_set_num_threads(threads);
  EXPECT_EQ(one.loss, two.loss);
  EXPECT_EQ(one.grads, two.grads);  // so a run resumes exactly whatever its thread count
}

// The recurrent backward loop alone: dgates, and the initial state's gradients, near float32's.
TEST(Bf16Training, BackwardLoopStaysNearFloat32) {
  if (!bf16_training_available(layout_of(75, 48, 2, 4).config)) GTEST_SKIP() << "this CPU has no AVX512_BF16";
  for (int H : {48, 64}) {
    const LstmShape shape{20, H};
    const int steps = 7, batch = 13;
    std::vector<float> params = normal_values(shape.parameters(), 4);
    for (float& p : params) p *= 0.2f;
    const LstmWeights<const float> w = shape.weights(static_cast<const float*>(params.data()));
    const std::vector<float> x = normal_values(static_cast<std::size_t>(steps) * batch * shape.input, 6);
    const std::vector<float> dy = normal_values(static_cast<std::size_t>(steps) * batch * H, 8);
    LstmActivations<float> acts;
    lstm_forward<float>(shape, w, x.data(), steps, batch, nullptr, nullptr, acts);
    std::vector<float> packed(kernels::packed_size(H));
    kernels::pack_recurrent(w.w_hh, H, packed.data());
    std::vector<std::uint16_t> packed_bf16(kernels::packed_recurrent_bf16_size(H));
    kernels::pack_recurrent_bf16(w.w_hh, H, packed_bf16.data());
    auto run = [&](bool bf16) {
      std::vector<float> grads(shape.parameters(), 0.0f), dh(static_cast<std::size_t>(batch) * H, 0.0f), dc(dh),
          dgates(static_cast<std::size_t>(steps) * batch * 4 * H);
      LstmWeights<float> g = shape.weights(grads.data());
      std::vector<std::uint32_t> pairs;
      if (bf16) kernels::backward_steps_bf16(w, packed_bf16.data(), H, acts, dy.data(), dh.data(), dc.data(), dgates.data(), g, pairs);
      else kernels::backward_steps(w, packed.data(), H, acts, dy.data(), dh.data(), dc.data(), dgates.data(), g);
      dgates.insert(dgates.end(), dh.begin(), dh.end());
      dgates.insert(dgates.end(), dc.begin(), dc.end());
      return dgates;
    };
    const std::vector<float> f32 = run(false), b16 = run(true);
    const double err = normwise(b16.data(), f32.data(), f32.size());
    std::printf("  H %d: the bf16 backward loop's dgates and initial-state gradients, normwise %.1e from float32\n", H,
                err);
    EXPECT_LT(err, 1e-2) << "H " << H;
    EXPECT_GT(err, 1e-6) << "H " << H << ": it rounded";
  }
}

}  // namespace
}  // namespace chor::nn
