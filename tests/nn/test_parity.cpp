// Numeric parity with the PyTorch reference (../shared/bench/peer_pytorch.py
// --cell peephole): same weights and input, same loss, head outputs and every
// gradient, in float32.
#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/npy.hpp"
#include "motion/clip_store.hpp"
#include "nn/model.hpp"
#include "test_util.hpp"

namespace chor::nn {
namespace {

namespace fs = std::filesystem;

fs::path fixture() { return fs::path(CHOR_SHARED_DATA) / ".." / "bench" / "parity-peephole-L2-H16-m3"; }

// ||a - b|| / ||b||
double normwise_relative(const float* a, const std::vector<float>& b) {
  double num = 0, den = 0;
  for (std::size_t i = 0; i < b.size(); ++i) {
    const double d = static_cast<double>(a[i]) - b[i];
    num += d * d;
    den += static_cast<double>(b[i]) * b[i];
  }
  return std::sqrt(num / den);
}

// max |a - b| / (|b| + floor) over the arrays
double worst_relative(const float* a, const std::vector<float>& b, double floor) {
  double worst = 0;
  for (std::size_t i = 0; i < b.size(); ++i)
    worst = std::max(worst, std::abs(static_cast<double>(a[i]) - b[i]) / (std::abs(b[i]) + floor));
  return worst;
}

TEST(Parity, PeepholeModelMatchesPyTorchReference) {
  ASSERT_TRUE(fs::exists(fixture() / "manifest.json")) << fixture();
  const nlohmann::json manifest = read_json_file(fixture() / "manifest.json");
  const int steps = manifest["seq"], batch = manifest["batch"], m = manifest["mix"], c = manifest["c"];
  const ModelLayout layout = make_layout({.input = c, .hidden = manifest["hidden"], .layers = manifest["layers"],
                                          .mixtures = m, .diagonal_sigma = false, .sigma_min = 1e-4});
  std::vector<float> params(layout.parameters, 0.f);
  for (const auto& [name, entry] : manifest["parameters"].items()) {
    const TensorInfo* t = layout.find(name);
    ASSERT_NE(t, nullptr) << "chor has no tensor " << name;
    const auto a = load_npy_f32(fixture() / entry["value"].get<std::string>());
    ASSERT_EQ(a.shape, t->shape) << name;
    std::copy(a.data.begin(), a.data.end(), params.begin() + static_cast<std::ptrdiff_t>(t->offset));
  }
  ASSERT_EQ(manifest["parameters"].size(), layout.tensors.size());
  const auto x = load_npy_f32(fixture() / "x.npy");
  ASSERT_EQ(x.shape, (std::vector<std::size_t>{std::size_t(steps + 1), std::size_t(batch), std::size_t(c)}));

  ModelWorkspace<float> ws;
  std::vector<float> grads(layout.parameters, 0.f);
  const double loss = model_loss(layout, params.data(), x.data.data(), steps, batch, ws, grads.data());
  EXPECT_NEAR(loss, manifest["loss"].get<double>(), 1e-5 * std::abs(manifest["loss"].get<double>()));

  // Head outputs: chor's z rows are [alpha logits | log sigma | mu], the reference's three arrays.
  const auto za = load_npy_f32(fixture() / "z_alpha.npy");
  const auto ls = load_npy_f32(fixture() / "log_sigma.npy");
  const auto mu = load_npy_f32(fixture() / "mu.npy");
  const int out = layout.head.outputs();
  std::vector<float> mine_a, mine_s, mine_mu;
  for (int r = 0; r < steps * batch; ++r) {
    const float* z = ws.z.data() + static_cast<std::size_t>(r) * out;
    mine_a.insert(mine_a.end(), z, z + m);
    mine_s.insert(mine_s.end(), z + m, z + 2 * m);
    mine_mu.insert(mine_mu.end(), z + 2 * m, z + out);
  }
  EXPECT_LT(worst_relative(mine_a.data(), za.data, 1e-3), 1e-5);
  EXPECT_LT(worst_relative(mine_s.data(), ls.data, 1e-3), 1e-5);
  EXPECT_LT(worst_relative(mine_mu.data(), mu.data, 1e-3), 1e-5);

  for (const auto& [name, entry] : manifest["parameters"].items()) {
    const TensorInfo* t = layout.find(name);
    const auto g = load_npy_f32(fixture() / entry["grad"].get<std::string>());
    double scale = 0;
    for (float v : g.data) scale = std::max(scale, static_cast<double>(std::abs(v)));
    // Relative to each element, with a floor of 1e-3 of the tensor's largest gradient.
    const double err = worst_relative(grads.data() + t->offset, g.data, 1e-3 * scale);
    const double norm_err = normwise_relative(grads.data() + t->offset, g.data);
    EXPECT_LT(err, 1e-4) << name;
    EXPECT_LT(norm_err, 1e-5) << name;
    std::printf("  %-24s normwise %.2e, worst element %.2e\n", name.c_str(), norm_err, err);
  }
}

}  // namespace
}  // namespace chor::nn
