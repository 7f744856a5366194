// Numeric parity with the PyTorch reference (../shared/bench/peer_pytorch.py
// --cell peephole): same weights and input, same loss, head outputs, every
// gradient and final recurrent state (h and c of every layer), in float32,
// for each MDN configuration: the paper's (isotropic sigma, absolute target;
// the shared fixture, whose state tests/nn/parity/make_fixtures.py recomputes)
// and the fixtures that script commits under tests/nn/parity/ (diagonal
// sigma, delta target, both).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/npy.hpp"
#include "motion/clip_store.hpp"
#include "nn/model.hpp"
#include "test_util.hpp"

namespace chor::nn {
namespace {

namespace fs = std::filesystem;

fs::path shared_fixture() { return fs::path(CHOR_SHARED_DATA) / ".." / "bench" / "parity-peephole-L2-H16-m3"; }
fs::path committed_fixture(const std::string& name) { return fs::path(CHOR_SOURCE_DIR) / "tests/nn/parity" / name; }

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

// A forward quantity (head outputs, states): elements within 1e-5 of their
// size (floor 1e-3), the whole within 1e-5 normwise.
void expect_close(const char* what, const float* mine, const std::vector<float>& ref) {
  const double err = worst_relative(mine, ref, 1e-3), norm_err = normwise_relative(mine, ref);
  EXPECT_LT(err, 1e-5) << what;
  EXPECT_LT(norm_err, 1e-5) << what;
  std::printf("  %-24s normwise %.2e, worst element %.2e\n", what, norm_err, err);
}

// One forward/backward of chor's float model_loss against a fixture of
// manifest.json and .npy files: the loss, the head outputs z (split as the
// reference saves them), every parameter gradient and the final h and c of
// every layer. The manifest's diagonal_sigma and target (absent: false,
// absolute) give the configuration; `state_dir` holds h_n.npy and c_n.npy
// when the fixture itself does not.
void expect_parity(const fs::path& dir, const fs::path& state_dir) {
  ASSERT_TRUE(fs::exists(dir / "manifest.json")) << dir;
  const nlohmann::json manifest = read_json_file(dir / "manifest.json");
  const int steps = manifest["seq"], batch = manifest["batch"], m = manifest["mix"], c = manifest["c"];
  const int hidden = manifest["hidden"], layers = manifest["layers"];
  ASSERT_EQ(manifest.value("cell", std::string("peephole")), "peephole");
  const std::string target = manifest.value("target", std::string("absolute"));
  ASSERT_TRUE(target == "absolute" || target == "delta") << target;
  const ModelLayout layout = make_layout({.input = c, .hidden = hidden, .layers = layers, .mixtures = m,
                                          .diagonal_sigma = manifest.value("diagonal_sigma", false),
                                          .sigma_min = manifest.value("sigma_min", 1e-4),
                                          .delta = target == "delta"});
  std::vector<float> params(layout.parameters, 0.f);
  for (const auto& [name, entry] : manifest["parameters"].items()) {
    const TensorInfo* t = layout.find(name);
    ASSERT_NE(t, nullptr) << "chor has no tensor " << name;
    const auto a = load_npy_f32(dir / entry["value"].get<std::string>());
    ASSERT_EQ(a.shape, t->shape) << name;
    std::copy(a.data.begin(), a.data.end(), params.begin() + static_cast<std::ptrdiff_t>(t->offset));
  }
  ASSERT_EQ(manifest["parameters"].size(), layout.tensors.size());
  const auto x = load_npy_f32(dir / "x.npy");
  ASSERT_EQ(x.shape, (std::vector<std::size_t>{std::size_t(steps + 1), std::size_t(batch), std::size_t(c)}));

  ModelWorkspace<float> ws;
  RecurrentState<float> state;  // empty: from zeros, and it receives the final state
  std::vector<float> grads(layout.parameters, 0.f);
  const double loss = model_loss(layout, params.data(), x.data.data(), steps, batch, ws, grads.data(), &state);
  const double ref_loss = manifest["loss"].get<double>();
  EXPECT_NEAR(loss, ref_loss, 1e-5 * std::abs(ref_loss));
  std::printf("  %-24s %.8g (PyTorch %.8g), relative %.2e\n", "loss", loss, ref_loss,
              std::abs(loss - ref_loss) / std::abs(ref_loss));

  // Head outputs: chor's z rows are [alpha logits (m) | log sigma (m*s) | mu (m*c)], the reference's three arrays.
  const int out = layout.head.outputs(), sv = layout.head.sigma_values();
  const auto za = load_npy_f32(dir / "z_alpha.npy");
  const auto ls = load_npy_f32(dir / "log_sigma.npy");
  const auto mu = load_npy_f32(dir / "mu.npy");
  const std::size_t rows = static_cast<std::size_t>(steps) * batch;
  ASSERT_EQ(za.data.size(), rows * m);
  ASSERT_EQ(ls.data.size(), rows * m * sv);
  ASSERT_EQ(mu.data.size(), rows * m * c);
  std::vector<float> mine_a, mine_s, mine_mu;
  for (std::size_t r = 0; r < rows; ++r) {
    const float* z = ws.z.data() + r * out;
    mine_a.insert(mine_a.end(), z, z + m);
    mine_s.insert(mine_s.end(), z + m, z + m + m * sv);
    mine_mu.insert(mine_mu.end(), z + m + m * sv, z + out);
  }
  expect_close("z_alpha", mine_a.data(), za.data);
  expect_close("log_sigma", mine_s.data(), ls.data);
  expect_close("mu", mine_mu.data(), mu.data);

  for (const auto& [name, entry] : manifest["parameters"].items()) {
    const TensorInfo* t = layout.find(name);
    const auto g = load_npy_f32(dir / entry["grad"].get<std::string>());
    ASSERT_EQ(g.shape, t->shape) << name;
    double scale = 0;
    for (float v : g.data) scale = std::max(scale, static_cast<double>(std::abs(v)));
    // Relative to each element, with a floor of 1e-3 of the tensor's largest gradient.
    const double err = worst_relative(grads.data() + t->offset, g.data, 1e-3 * scale);
    const double norm_err = normwise_relative(grads.data() + t->offset, g.data);
    EXPECT_LT(err, 1e-4) << name;
    EXPECT_LT(norm_err, 1e-5) << name;
    std::printf("  %-24s normwise %.2e, worst element %.2e\n", name.c_str(), norm_err, err);
  }

  // The final recurrent state, [L, B, H] in the reference (torch.nn.LSTM's h_n, c_n), [L][B, H] in chor.
  const auto h_n = load_npy_f32(state_dir / "h_n.npy");
  const auto c_n = load_npy_f32(state_dir / "c_n.npy");
  const std::vector<std::size_t> state_shape{std::size_t(layers), std::size_t(batch), std::size_t(hidden)};
  ASSERT_EQ(h_n.shape, state_shape);
  ASSERT_EQ(c_n.shape, state_shape);
  ASSERT_EQ(state.h.size(), std::size_t(layers));
  ASSERT_EQ(state.c.size(), std::size_t(layers));
  const std::size_t n = static_cast<std::size_t>(batch) * hidden;
  for (int l = 0; l < layers; ++l) {
    ASSERT_EQ(state.h[l].size(), n);
    ASSERT_EQ(state.c[l].size(), n);
    const auto layer = [&](const std::vector<float>& a) {
      return std::vector<float>(a.begin() + static_cast<std::ptrdiff_t>(l * n),
                                a.begin() + static_cast<std::ptrdiff_t>((l + 1) * n));
    };
    expect_close(("h_n layer " + std::to_string(l)).c_str(), state.h[l].data(), layer(h_n.data));
    expect_close(("c_n layer " + std::to_string(l)).c_str(), state.c[l].data(), layer(c_n.data));
  }
}

// Each: loss, head outputs, every gradient and the final h and c of every layer.
TEST(Parity, IsotropicSigmaMatchesPyTorch) {
  expect_parity(shared_fixture(), committed_fixture("peephole-L2-H16-m3-state"));
}

TEST(Parity, DiagonalSigmaMatchesPyTorch) {
  const fs::path dir = committed_fixture("peephole-L2-H16-m3-diagonal");
  expect_parity(dir, dir);
}

TEST(Parity, DeltaTargetMatchesPyTorch) {
  const fs::path dir = committed_fixture("peephole-L2-H16-m3-delta");
  expect_parity(dir, dir);
}

TEST(Parity, DiagonalSigmaWithDeltaTargetMatchesPyTorch) {
  const fs::path dir = committed_fixture("peephole-L2-H16-m3-diagonal-delta");
  expect_parity(dir, dir);
}

}  // namespace
}  // namespace chor::nn
