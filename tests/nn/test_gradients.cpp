// Every analytic gradient against central finite differences, in double
// precision so that the check can be tight (relative error < 1e-6).
#include <cmath>
#include <functional>
#include <random>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "nn/lstm.hpp"
#include "nn/head.hpp"
#include "nn/model.hpp"

namespace chor::nn {
namespace {

std::vector<double> random_vector(std::size_t n, std::mt19937_64& rng, double scale = 1.0) {
  std::uniform_real_distribution<double> u(-scale, scale);
  std::vector<double> v(n);
  for (double& x : v) x = u(rng);
  return v;
}

// Compares analytic[i] with (f(v + eps e_i) - f(v - eps e_i)) / 2 eps for every i.
void check_gradient(const char* what, std::vector<double>& v, const std::vector<double>& analytic,
                    const std::function<double()>& f) {
  ASSERT_EQ(v.size(), analytic.size()) << what;
  const double eps = 1e-5;
  double worst = 0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    const double keep = v[i];
    v[i] = keep + eps;
    const double up = f();
    v[i] = keep - eps;
    const double down = f();
    v[i] = keep;
    const double numeric = (up - down) / (2 * eps);
    // Relative error; below 1e-3 in size, absolute (rounding in the differences is ~1e-10).
    const double err = std::abs(numeric - analytic[i]) / std::max(1e-3, std::abs(numeric) + std::abs(analytic[i]));
    worst = std::max(worst, err);
    EXPECT_LT(err, 1e-6) << what << "[" << i << "]: analytic " << analytic[i] << " numeric " << numeric;
  }
  EXPECT_GT(v.size(), 0u);
  std::printf("  %-28s %5zu values, worst relative error %.2e\n", what, v.size(), worst);
}

TEST(GradientCheck, PeepholeLstmLayer) {
  std::mt19937_64 rng(7);
  const LstmShape shape{3, 4};
  const int steps = 5, batch = 2, H = shape.hidden;
  std::vector<double> params = random_vector(shape.parameters(), rng, 0.6);
  std::vector<double> x = random_vector(static_cast<std::size_t>(steps) * batch * shape.input, rng);
  std::vector<double> h0 = random_vector(static_cast<std::size_t>(batch) * H, rng, 0.5);
  std::vector<double> c0 = random_vector(static_cast<std::size_t>(batch) * H, rng, 0.5);
  // A loss that weighs every output and the final state: L = r.y + rh.h_T + rc.c_T
  const std::vector<double> r = random_vector(static_cast<std::size_t>(steps) * batch * H, rng);
  const std::vector<double> rh = random_vector(static_cast<std::size_t>(batch) * H, rng);
  const std::vector<double> rc = random_vector(static_cast<std::size_t>(batch) * H, rng);
  LstmActivations<double> acts;
  auto loss = [&] {
    lstm_forward(shape, shape.weights(std::as_const(params).data()), x.data(), steps, batch, h0.data(), c0.data(), acts);
    double l = 0;
    for (std::size_t i = 0; i < r.size(); ++i) l += r[i] * acts.outputs()[i];
    for (std::size_t i = 0; i < rh.size(); ++i) l += rh[i] * acts.last_hidden()[i] + rc[i] * acts.last_cell()[i];
    return l;
  };
  loss();
  std::vector<double> grads(params.size(), 0.0), dx(x.size()), dh0(h0.size()), dc0(c0.size());
  LstmWeights<double> g = shape.weights(grads.data());
  LstmBackwardScratch<double> scratch;
  lstm_backward(shape, shape.weights(std::as_const(params).data()), x.data(), acts, r.data(), rh.data(), rc.data(), g, dx.data(),
                dh0.data(), dc0.data(), scratch);
  check_gradient("lstm parameters", params, grads, loss);
  check_gradient("lstm input", x, dx, loss);
  check_gradient("lstm h0", h0, dh0, loss);
  check_gradient("lstm c0", c0, dc0, loss);
}

void check_mdn(bool diagonal) {
  std::mt19937_64 rng(diagonal ? 11 : 13);
  const HeadShape shape{5, 4, 3, diagonal, std::log(1e-4)};
  const int rows = 6;
  std::vector<double> params = random_vector(shape.parameters(), rng, 0.5);
  std::vector<double> h = random_vector(static_cast<std::size_t>(rows) * shape.hidden, rng);
  const std::vector<double> target = random_vector(static_cast<std::size_t>(rows) * shape.dims, rng);
  std::vector<double> z(static_cast<std::size_t>(rows) * shape.outputs()), dz(z.size());
  auto loss = [&] {
    head_project(shape, head_weights(shape, std::as_const(params).data()), h.data(), rows, z.data());
    return mdn_nll(shape, z.data(), target.data(), rows, static_cast<double*>(nullptr), 1.0);
  };
  loss();
  mdn_nll(shape, z.data(), target.data(), rows, dz.data(), 1.0);
  std::vector<double> grads(params.size(), 0.0), dh(h.size());
  HeadWeights<double> g = head_weights(shape, grads.data());
  head_project_backward(shape, head_weights(shape, std::as_const(params).data()), h.data(), dz.data(), rows, g, dh.data());
  check_gradient(diagonal ? "mdn (diagonal) parameters" : "mdn parameters", params, grads, loss);
  check_gradient(diagonal ? "mdn (diagonal) input" : "mdn input", h, dh, loss);
}

TEST(GradientCheck, MdnHeadIsotropicSigma) { check_mdn(false); }
TEST(GradientCheck, MdnHeadDiagonalSigma) { check_mdn(true); }

TEST(GradientCheck, WholeModel) {
  struct Variant {
    const char* name;
    bool diagonal, delta;
    HeadKind head;
  };
  for (const Variant& v : {Variant{"model", false, false, HeadKind::Mdn},
                           Variant{"model (diagonal sigma)", true, false, HeadKind::Mdn},
                           Variant{"model (delta target)", false, true, HeadKind::Mdn},
                           Variant{"model (MSE regression)", false, false, HeadKind::Mse}}) {
    const bool diagonal = v.diagonal;
    std::mt19937_64 rng(diagonal ? 17 : 19);
    const ModelLayout layout = make_layout({.input = 4, .hidden = 5, .layers = 3, .mixtures = 3,
                                            .diagonal_sigma = diagonal, .sigma_min = 1e-4, .delta = v.delta,
                                            .head = v.head});
    std::vector<double> params;
    init_parameters(layout, 5, params);
    for (double& p : params) p *= 2;  // larger weights: gates away from their linear middle
    const int steps = 4, batch = 2;
    const std::vector<double> x = random_vector(static_cast<std::size_t>(steps + 1) * batch * 4, rng);
    ModelWorkspace<double> ws;
    auto loss = [&] { return model_loss<double>(layout, params.data(), x.data(), steps, batch, ws, nullptr); };
    std::vector<double> grads(params.size(), 0.0);
    model_loss(layout, params.data(), x.data(), steps, batch, ws, grads.data());
    check_gradient(v.name, params, grads, loss);
  }
}

// Dropout between layers with a fixed mask (half the values dropped, the
// others scaled by 2), from a carried state (truncated BPTT) and on a noisy
// copy of the input: every parameter tensor of the three layers and the head.
TEST(GradientCheck, WholeModelWithDropoutBetweenLayers) {
  std::mt19937_64 rng(23);
  const ModelLayout layout = make_layout({.input = 4, .hidden = 5, .layers = 3, .mixtures = 3});
  std::vector<double> params;
  init_parameters(layout, 5, params);
  for (double& p : params) p *= 2;
  const int steps = 4, batch = 2, H = 5;
  const std::vector<double> x = random_vector(static_cast<std::size_t>(steps + 1) * batch * 4, rng);
  const std::vector<double> read = random_vector(static_cast<std::size_t>(steps) * batch * 4, rng);
  LayerDropout<double> dropout;
  std::bernoulli_distribution keep(0.5);
  for (int l = 0; l < 2; ++l) {
    dropout.masks.emplace_back(static_cast<std::size_t>(steps) * batch * H);
    for (double& m : dropout.masks.back()) m = keep(rng) ? 2.0 : 0.0;
  }
  RecurrentState<double> start;
  for (int l = 0; l < 3; ++l) {
    start.h.push_back(random_vector(static_cast<std::size_t>(batch) * H, rng, 0.5));
    start.c.push_back(random_vector(static_cast<std::size_t>(batch) * H, rng, 0.5));
  }
  ModelWorkspace<double> ws;
  auto loss_into = [&](double* grads) {
    RecurrentState<double> state = start;  // model_loss hands the final state back in it
    return model_loss<double>(layout, params.data(), x.data(), steps, batch, ws, grads, &state, read.data(), &dropout);
  };
  std::vector<double> grads(params.size(), 0.0);
  const double masked = loss_into(grads.data());
  check_gradient("model (dropout between layers)", params, grads, [&] { return loss_into(nullptr); });
  // The masks do reach the loss.
  RecurrentState<double> state = start;
  EXPECT_NE(masked,
            model_loss<double>(layout, params.data(), x.data(), steps, batch, ws, nullptr, &state, read.data()));
}

// A model that reads more than it predicts (ModelConfig::condition): frames
// [own (3) | condition (2)], the head predicting the own 3. Every parameter,
// layer 0's W_ih columns that read the condition among them; the delta
// variants read a noisy copy of the window, so that the target's offsets come
// from the frame read, not from x.
TEST(GradientCheck, WholeModelReadingACondition) {
  struct Variant {
    const char* name;
    bool diagonal, delta;
    HeadKind head;
  };
  const int own = 3, condition = 2, width = own + condition, H = 4, steps = 4, batch = 2;
  for (const Variant& v : {Variant{"condition", false, false, HeadKind::Mdn},
                           Variant{"condition (diagonal sigma)", true, false, HeadKind::Mdn},
                           Variant{"condition (delta target)", false, true, HeadKind::Mdn},
                           Variant{"condition (delta, diagonal)", true, true, HeadKind::Mdn},
                           Variant{"condition (MSE regression)", false, false, HeadKind::Mse}}) {
    std::mt19937_64 rng(29 + 2 * v.diagonal + v.delta);
    const ModelLayout layout = make_layout({.input = own, .hidden = H, .layers = 2, .mixtures = 2,
                                            .diagonal_sigma = v.diagonal, .sigma_min = 1e-4, .delta = v.delta,
                                            .head = v.head, .condition = condition});
    const TensorInfo* w_ih = layout.find("rnn.layers.0.weight_ih");
    ASSERT_NE(w_ih, nullptr);
    ASSERT_EQ(w_ih->shape, (std::vector<std::size_t>{4 * H, width}));
    EXPECT_EQ(layout.head.dims, own) << "the head predicts the own values only";
    std::vector<double> params;
    init_parameters(layout, 5, params);
    for (double& p : params) p *= 2;
    const std::vector<double> x = random_vector(static_cast<std::size_t>(steps + 1) * batch * width, rng);
    const std::vector<double> noisy = random_vector(static_cast<std::size_t>(steps) * batch * width, rng);
    const double* read = v.delta ? noisy.data() : nullptr;
    ModelWorkspace<double> ws;
    auto loss = [&] {
      return model_loss<double>(layout, params.data(), x.data(), steps, batch, ws, nullptr, nullptr, read);
    };
    std::vector<double> grads(params.size(), 0.0);
    model_loss<double>(layout, params.data(), x.data(), steps, batch, ws, grads.data(), nullptr, read);
    check_gradient(v.name, params, grads, loss);
    // The condition's columns of W_ih [4H, width] do get a gradient.
    double condition_columns = 0;
    for (std::size_t row = 0; row < 4 * H; ++row)
      for (int k = own; k < width; ++k) condition_columns += std::abs(grads[w_ih->offset + row * width + k]);
    EXPECT_GT(condition_columns, 1e-3) << v.name;
  }
}

TEST(Mdn, NllIsStableForFarAwayTargetsAndNarrowWidths) {
  // Targets 1e4 sigmas away overflow a naive exp(); log-sum-exp keeps the loss finite.
  const HeadShape shape{1, 2, 2, false, std::log(1e-4)};
  std::vector<double> z = {0.0, 0.0, -3.0, -3.0, 0.0, 0.0, 1.0, 1.0};
  const std::vector<double> target = {500.0, -500.0};
  std::vector<double> dz(z.size());
  const double nll = mdn_nll(shape, z.data(), target.data(), 1, dz.data(), 1.0);
  EXPECT_TRUE(std::isfinite(nll));
  EXPECT_GT(nll, 1e6);
  for (double d : dz) EXPECT_TRUE(std::isfinite(d));
  // Below the floor a width has no gradient and the loss uses the floor.
  z[2] = -50;
  const double floored = mdn_nll(shape, z.data(), target.data(), 1, dz.data(), 1.0);
  z[2] = std::log(1e-4);
  EXPECT_DOUBLE_EQ(floored, mdn_nll(shape, z.data(), target.data(), 1, static_cast<double*>(nullptr), 1.0));
  z[2] = -50;
  mdn_nll(shape, z.data(), target.data(), 1, dz.data(), 1.0);
  EXPECT_EQ(dz[2], 0.0);
}

TEST(Mdn, NllOfAStandardNormalMatchesTheFormula) {
  // One component, sigma 1, mean 0: NLL = c/2 log(2 pi) + |t|^2 / 2.
  const HeadShape shape{1, 3, 1, false, std::log(1e-4)};
  const std::vector<double> z = {0.3, 0.0, 0.0, 0.0, 0.0};
  const std::vector<double> t = {1.0, -2.0, 0.5};
  EXPECT_NEAR(mdn_nll(shape, z.data(), t.data(), 1, static_cast<double*>(nullptr), 1.0),
              1.5 * std::log(2 * M_PI) + 0.5 * (1 + 4 + 0.25), 1e-12);
}

}  // namespace
}  // namespace chor::nn
