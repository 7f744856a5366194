// The recurrent VAE's arithmetic (issue 32): every gradient against central
// finite differences in double, the KL term against its closed form, the
// decoder's input gradient (model_loss's dread), and the phrases' chaining.
#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "common/errors.hpp"
#include "nn/vae.hpp"

namespace chor::nn {
namespace {

constexpr int kFrame = 3, kLatent = 2, kPhrase = 3, kPhrases = 2, kBatch = 2;

VaeConfig small_vae(bool bidirectional = true) {
  VaeConfig c;
  c.decoder = {.input = kFrame, .hidden = 5, .layers = 2, .mixtures = 2, .condition = kLatent};
  c.encoder_hidden = 4;
  c.phrase = kPhrase;
  c.bidirectional = bidirectional;
  return c;
}

std::vector<double> normal(std::size_t n, std::uint64_t seed, double scale = 1) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> d(0, scale);
  std::vector<double> v(n);
  for (double& e : v) e = d(rng);
  return v;
}

std::vector<double> window() { return normal(static_cast<std::size_t>(kPhrases * kPhrase + 1) * kBatch * kFrame, 5); }

double loss_at(const VaeLayout& L, const std::vector<double>& params, const std::vector<double>& x,
               const std::vector<double>& eps, const VaeTerms& terms, const DecoderRead<double>& read = {}) {
  VaeWorkspace<double> ws;
  return vae_loss(L, params.data(), x.data(), kPhrases, kBatch, eps.data(), terms, ws, static_cast<double*>(nullptr),
                  read)
      .loss;
}

// Every parameter's gradient against (L(p + h) - L(p - h)) / 2h.
void expect_gradients_match(const VaeConfig& config, const VaeTerms& terms, const DecoderRead<double>& read = {}) {
  const VaeLayout L = make_vae_layout(config);
  std::vector<double> params;
  init_vae_parameters(L, 11, params);
  const std::vector<double> x = window(), eps = normal(static_cast<std::size_t>(kPhrases) * kBatch * kLatent, 6);
  VaeWorkspace<double> ws;
  std::vector<double> grads(L.parameters, 0.0);
  vae_loss(L, params.data(), x.data(), kPhrases, kBatch, eps.data(), terms, ws, grads.data(), read);
  const double h = 1e-6;
  double worst = 0;
  for (std::size_t i = 0; i < L.parameters; ++i) {
    std::vector<double> p = params;
    p[i] += h;
    const double up = loss_at(L, p, x, eps, terms, read);
    p[i] -= 2 * h;
    const double down = loss_at(L, p, x, eps, terms, read);
    const double numeric = (up - down) / (2 * h);
    const double err = std::abs(numeric - grads[i]) / std::max(1.0, std::abs(numeric));
    worst = std::max(worst, err);
    EXPECT_LT(err, 1e-6) << "parameter " << i << ": analytic " << grads[i] << ", numeric " << numeric;
  }
  ::testing::Test::RecordProperty("worst_relative_error", std::to_string(worst));
}

TEST(Vae, GradientsMatchFiniteDifferencesBidirectional) {
  expect_gradients_match(small_vae(true), {.beta = 0.7, .free_bits = 0});
}

TEST(Vae, GradientsMatchFiniteDifferencesOneDirectionWithFreeBits) {
  // Free bits of 0.05 nats: some dimensions above it (gradient), any below get none.
  expect_gradients_match(small_vae(false), {.beta = 1.3, .free_bits = 0.05});
}

// Denoising's read: the window's first K*P frames with noise on each frame's own values, z as it is.
DecoderRead<double> noisy_read(std::vector<double>& copy) {
  return [&copy](const std::vector<double>& window) {
    const std::size_t w = kFrame + kLatent, rows = static_cast<std::size_t>(kPhrases * kPhrase) * kBatch;
    const std::vector<double> noise = normal(rows * kFrame, 9, 0.5);
    copy.assign(window.begin(), window.begin() + static_cast<std::ptrdiff_t>(rows * w));
    for (std::size_t r = 0; r < rows; ++r)
      for (std::size_t d = 0; d < kFrame; ++d) copy[r * w + d] += noise[r * kFrame + d];
    return copy.data();
  };
}

TEST(Vae, GradientsMatchFiniteDifferencesWhenTheDecoderReadsANoisyWindow) {
  std::vector<double> copy;
  expect_gradients_match(small_vae(true), {.beta = 0.7, .free_bits = 0}, noisy_read(copy));
}

TEST(Vae, ANoisyDecoderReadChangesTheNllButNotTheEncodersCodes) {
  const VaeLayout L = make_vae_layout(small_vae(true));
  std::vector<double> params, copy;
  init_vae_parameters(L, 11, params);
  const std::vector<double> x = window();
  VaeWorkspace<double> plain, noisy;
  const VaeLoss a = vae_loss(L, params.data(), x.data(), kPhrases, kBatch, static_cast<const double*>(nullptr), {},
                             plain, static_cast<double*>(nullptr));
  const VaeLoss b = vae_loss(L, params.data(), x.data(), kPhrases, kBatch, static_cast<const double*>(nullptr), {},
                             noisy, static_cast<double*>(nullptr), noisy_read(copy));
  EXPECT_EQ(plain.stats, noisy.stats) << "the encoder read the decoder's noisy frames";
  EXPECT_EQ(a.kl, b.kl);
  EXPECT_GT(std::abs(a.nll - b.nll), 1e-6) << "the decoder did not read the noisy frames";
  // A read returning the window's own frames is the plain loss.
  std::vector<double> same;
  const DecoderRead<double> identity = [&same](const std::vector<double>& window) {
    same.assign(window.begin(), window.end() - static_cast<std::ptrdiff_t>(kBatch * (kFrame + kLatent)));
    return same.data();
  };
  VaeWorkspace<double> ws;
  EXPECT_EQ(vae_loss(L, params.data(), x.data(), kPhrases, kBatch, static_cast<const double*>(nullptr), {}, ws,
                     static_cast<double*>(nullptr), identity)
                .nll,
            a.nll);
}

TEST(Vae, TheKlTermIsItsClosedForm) {
  const VaeLayout L = make_vae_layout(small_vae());
  std::vector<double> params;
  init_vae_parameters(L, 2, params);
  const std::vector<double> x = window();
  VaeWorkspace<double> ws;
  const VaeLoss loss = vae_loss(L, params.data(), x.data(), kPhrases, kBatch, static_cast<const double*>(nullptr),
                                {.beta = 2, .free_bits = 0}, ws, static_cast<double*>(nullptr));
  // KL(N(mu, s^2) || N(0, 1)) = log(1/s) + (s^2 + mu^2)/2 - 1/2 per dimension, summed, then averaged over phrases.
  double kl = 0;
  const int rows = kPhrases * kBatch;
  for (int r = 0; r < rows; ++r)
    for (int j = 0; j < kLatent; ++j) {
      const double mu = ws.stats[r * 2 * kLatent + j], s = std::exp(ws.stats[r * 2 * kLatent + kLatent + j] / 2);
      kl += std::log(1 / s) + (s * s + mu * mu) / 2 - 0.5;
    }
  kl /= rows;
  EXPECT_NEAR(loss.kl, kl, 1e-12);
  EXPECT_NEAR(loss.loss, loss.nll + 2.0 * kl / kPhrase, 1e-12);
  // With eps null the decoder read the posterior means.
  for (int r = 0; r < rows; ++r)
    for (int j = 0; j < kLatent; ++j) EXPECT_EQ(ws.z[r * kLatent + j], ws.stats[r * 2 * kLatent + j]);
  // The decoder's NLL alone, given the same z, is the loss's.
  const std::vector<double> z = ws.z;
  EXPECT_NEAR(vae_decode_nll(L, params.data(), x.data(), kPhrases, kBatch, z.data(), ws), loss.nll, 1e-12);
}

TEST(Vae, FreeBitsHoldACollapsedDimensionAtItsAllowance) {
  const VaeLayout L = make_vae_layout(small_vae());
  std::vector<double> params;
  init_vae_parameters(L, 2, params);
  const std::vector<double> x = window();
  VaeWorkspace<double> ws;
  const VaeLoss plain = vae_loss(L, params.data(), x.data(), kPhrases, kBatch, static_cast<const double*>(nullptr),
                                 {.beta = 1, .free_bits = 0}, ws, static_cast<double*>(nullptr));
  // An allowance above every dimension's KL: the term is latent * allowance, whatever the posterior.
  const VaeLoss held = vae_loss(L, params.data(), x.data(), kPhrases, kBatch, static_cast<const double*>(nullptr),
                                {.beta = 1, .free_bits = 100}, ws, static_cast<double*>(nullptr));
  EXPECT_DOUBLE_EQ(held.kl, plain.kl);
  EXPECT_NEAR(held.loss, held.nll + kLatent * 100.0 / kPhrase, 1e-9);
}

// model_loss's dread: the gradient of the loss with respect to what layer 0 read.
TEST(Vae, TheDecodersInputGradientMatchesFiniteDifferences) {
  const ModelLayout L = make_layout({.input = kFrame, .hidden = 5, .layers = 2, .mixtures = 2, .condition = kLatent});
  std::vector<double> params;
  init_parameters(L, 4, params);
  const int steps = 4, w = kFrame + kLatent;
  std::vector<double> x = normal(static_cast<std::size_t>(steps + 1) * kBatch * w, 9);
  ModelWorkspace<double> ws;
  std::vector<double> grads(L.parameters, 0.0), dread(static_cast<std::size_t>(steps) * kBatch * w);
  model_loss<double>(L, params.data(), x.data(), steps, kBatch, ws, grads.data(), nullptr, nullptr, nullptr, {},
                     dread.data());
  for (std::size_t i = 0; i < dread.size(); ++i) {
    if (static_cast<int>(i % w) < kFrame) continue;  // own values are targets too: only the condition is pure input
    std::vector<double> up = x, down = x;
    up[i] += 1e-6;
    down[i] -= 1e-6;
    const double numeric = (model_loss(L, params.data(), up.data(), steps, kBatch, ws, static_cast<double*>(nullptr)) -
                            model_loss(L, params.data(), down.data(), steps, kBatch, ws, static_cast<double*>(nullptr))) /
                           2e-6;
    EXPECT_NEAR(dread[i], numeric, 1e-7 * std::max(1.0, std::abs(numeric))) << i;
  }
}

// Each phrase's z is read by its own rows alone: changing phrase 1's code leaves
// phrase 0's predictions as they were, and moves phrase 1's.
TEST(Vae, EachPhrasesCodeIsReadByItsOwnRows) {
  const VaeLayout L = make_vae_layout(small_vae());
  std::vector<double> params;
  init_vae_parameters(L, 8, params);
  const std::vector<double> x = window();
  std::vector<double> z = normal(static_cast<std::size_t>(kPhrases) * kBatch * kLatent, 3);
  VaeWorkspace<double> ws;
  vae_decode_nll(L, params.data(), x.data(), kPhrases, kBatch, z.data(), ws);
  const std::vector<double> before = ws.decoder.z;
  for (int b = 0; b < kBatch; ++b) z[(1 * kBatch + b) * kLatent] += 1.0;
  vae_decode_nll(L, params.data(), x.data(), kPhrases, kBatch, z.data(), ws);
  const std::size_t per_row = static_cast<std::size_t>(L.decoder.head.outputs());
  const std::size_t first = static_cast<std::size_t>(kPhrase) * kBatch * per_row;  // phrase 0's rows
  for (std::size_t i = 0; i < first; ++i) EXPECT_EQ(ws.decoder.z[i], before[i]) << i;
  double moved = 0;
  for (std::size_t i = first; i < before.size(); ++i) moved += std::abs(ws.decoder.z[i] - before[i]);
  EXPECT_GT(moved, 1e-6);
}

// In float, the encoder's time loops run on the AVX-512 kernels (where the CPU has them and
// 32 cells a direction fit their blocks): the loss and every gradient agree with double's.
TEST(Vae, FloatOnTheKernelsAgreesWithDouble) {
  VaeConfig c = small_vae();
  c.encoder_hidden = 32;
  c.decoder.hidden = 32;
  const VaeLayout L = make_vae_layout(c);
  std::vector<double> pd;
  init_vae_parameters(L, 5, pd);
  const std::vector<double> xd = window(), ed = normal(static_cast<std::size_t>(kPhrases) * kBatch * kLatent, 6);
  const std::vector<float> pf(pd.begin(), pd.end()), xf(xd.begin(), xd.end()), ef(ed.begin(), ed.end());
  VaeWorkspace<double> wd;
  VaeWorkspace<float> wf;
  std::vector<double> gd(L.parameters, 0.0);
  std::vector<float> gf(L.parameters, 0.f);
  const VaeTerms terms{.beta = 0.5, .free_bits = 0};
  const VaeLoss ld = vae_loss(L, pd.data(), xd.data(), kPhrases, kBatch, ed.data(), terms, wd, gd.data());
  const VaeLoss lf = vae_loss(L, pf.data(), xf.data(), kPhrases, kBatch, ef.data(), terms, wf, gf.data());
  EXPECT_NEAR(lf.loss, ld.loss, 1e-4 * std::max(1.0, std::abs(ld.loss)));
  EXPECT_NEAR(lf.kl, ld.kl, 1e-4);
  double worst = 0, largest = 0;
  for (std::size_t i = 0; i < gd.size(); ++i) {
    worst = std::max(worst, std::abs(gf[i] - gd[i]));
    largest = std::max(largest, std::abs(gd[i]));
  }
  EXPECT_LT(worst, 1e-4 * std::max(1.0, largest)) << "largest gradient " << largest;
  // The encoder's part moved: a gradient there that is all zero would pass the rest.
  double encoder = 0;
  for (std::size_t i = L.encoder_offset(0); i < L.parameters; ++i) encoder = std::max(encoder, std::abs(gd[i]));
  EXPECT_GT(encoder, 1e-6);
}

TEST(Vae, BadShapesAreRefusedNamingTheFlag) {
  VaeConfig c = small_vae();
  c.decoder.condition = 0;
  EXPECT_THROW(make_vae_layout(c), ParameterError);
  c = small_vae();
  c.phrase = 1;
  try {
    make_vae_layout(c);
    ADD_FAILURE() << "a one-frame phrase was taken";
  } catch (const ParameterError& e) {
    EXPECT_NE(std::string(e.what()).find("--phrase-seconds"), std::string::npos) << e.what();
  }
}

TEST(Vae, TheLayoutPutsTheDecoderFirstAndNamesEveryTensor) {
  const VaeLayout L = make_vae_layout(small_vae());
  EXPECT_EQ(L.tensors.front().offset, 0u);
  EXPECT_EQ(L.encoder_offset(0), L.decoder.parameters);
  std::size_t total = 0;
  for (const TensorInfo& t : L.tensors) total += t.size;
  EXPECT_EQ(total, L.parameters);
  EXPECT_EQ(L.tensors.back().name, "posterior.lin.bias");
  EXPECT_EQ(L.tensors.back().size, 2u * kLatent);
}

}  // namespace
}  // namespace chor::nn
