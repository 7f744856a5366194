// Dropout between the LSTM layers (nn::LayerDropout) beyond its gradients
// (test_gradients.cpp): a mask of ones is the plain model bit for bit, on the
// AVX-512 path and the BLAS path; a mask reaches only the layer above it; and
// masks that do not fit are refused.
#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "nn/model.hpp"

namespace chor::nn {
namespace {

template <typename T>
struct Stack {
  ModelLayout layout;
  std::vector<T> params, x;
  int steps = 6, batch = 3;
  Stack(int hidden, int layers) : layout(make_layout({.input = 7, .hidden = hidden, .layers = layers, .mixtures = 2})) {
    init_parameters(layout, 3, params);
    std::mt19937_64 rng(9);
    std::normal_distribution<double> n(0, 1);
    x.resize(static_cast<std::size_t>(steps + 1) * batch * 7);
    for (T& v : x) v = static_cast<T>(n(rng));
  }
  std::size_t mask_size() const { return static_cast<std::size_t>(steps) * batch * layout.config.hidden; }
  LayerDropout<T> masks_of(T value) const {
    return {std::vector<std::vector<T>>(static_cast<std::size_t>(layout.config.layers - 1),
                                        std::vector<T>(mask_size(), value))};
  }
};

template <typename T>
void expect_ones_change_nothing(int hidden) {
  Stack<T> s(hidden, 3);
  ModelWorkspace<T> ws;
  std::vector<T> plain(s.params.size()), masked(s.params.size());
  const double a = model_loss<T>(s.layout, s.params.data(), s.x.data(), s.steps, s.batch, ws, plain.data());
  const LayerDropout<T> ones = s.masks_of(T(1));
  const double b = model_loss<T>(s.layout, s.params.data(), s.x.data(), s.steps, s.batch, ws, masked.data(), nullptr,
                                 nullptr, &ones);
  EXPECT_EQ(a, b) << "H " << hidden;
  EXPECT_TRUE(plain == masked) << "H " << hidden << ": the gradients differ";
  // No masks at all (what training with p = 0 passes) is the plain path too.
  const LayerDropout<T> none;
  std::fill(masked.begin(), masked.end(), T(0));
  EXPECT_EQ(a, model_loss<T>(s.layout, s.params.data(), s.x.data(), s.steps, s.batch, ws, masked.data(), nullptr,
                             nullptr, &none));
  EXPECT_TRUE(plain == masked);
}

TEST(LayerDropout, AMaskOfOnesIsThePlainModelBitForBit) {
  expect_ones_change_nothing<float>(16);   // the AVX-512 time loops where the CPU has them
  expect_ones_change_nothing<float>(12);   // the BLAS path
  expect_ones_change_nothing<double>(12);
}

TEST(LayerDropout, AllDroppedCutsTheLayersBelowFromTheLoss) {
  // Every output of layer 0 dropped: layer 1 reads zeros, so layer 0's
  // weights get no gradient, while the layers above still learn.
  Stack<double> s(8, 2);
  ModelWorkspace<double> ws;
  std::vector<double> grads(s.params.size(), 0.0);
  const LayerDropout<double> zeros = s.masks_of(0.0);
  model_loss<double>(s.layout, s.params.data(), s.x.data(), s.steps, s.batch, ws, grads.data(), nullptr, nullptr,
                     &zeros);
  const std::size_t layer1 = s.layout.lstm_offset(1);
  double below = 0, above = 0;
  for (std::size_t i = 0; i < grads.size(); ++i) (i < layer1 ? below : above) += std::abs(grads[i]);
  EXPECT_EQ(below, 0.0);
  EXPECT_GT(above, 0.0);
}

TEST(LayerDropout, MasksThatDoNotFitAreRefused) {
  Stack<float> s(8, 3);
  ModelWorkspace<float> ws;
  LayerDropout<float> one_layer = s.masks_of(1.f);
  one_layer.masks.pop_back();
  EXPECT_THROW(model_loss<float>(s.layout, s.params.data(), s.x.data(), s.steps, s.batch, ws, nullptr, nullptr,
                                 nullptr, &one_layer),
               std::invalid_argument);
  LayerDropout<float> short_mask = s.masks_of(1.f);
  short_mask.masks[1].pop_back();
  EXPECT_THROW(model_loss<float>(s.layout, s.params.data(), s.x.data(), s.steps, s.batch, ws, nullptr, nullptr,
                                 nullptr, &short_mask),
               std::invalid_argument);
}

}  // namespace
}  // namespace chor::nn
