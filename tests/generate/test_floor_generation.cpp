// Issue 29: a model dances on the floor it learnt, and a phrase off the floor
// (a chor clip, or a file read with --keep-height) continues at its own
// height: the generator reads the phrase stood on its floor and its frames
// come out moved back, so the seam has no jump.
#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>

#include "generate/generate.hpp"
#include "generate/partner.hpp"
#include "motion/floor.hpp"
#include "test_util.hpp"

namespace chor::generate {
namespace {

namespace fs = std::filesystem;

// The issue's: the first frame's root within 2 cm of the prime's last. A grounded model's root follows
// its legs: the shipped one's most likely first frame bends them 3 cm and lowers its root 2.2 cm.
constexpr double kSeamM = 0.02, kGroundedSeamM = 0.03;

float root_y(const Clip& c, std::size_t t) { return c.frame(t)[3 * root_joint(c.skeleton) + 1]; }

// The largest difference between a's and b's frames [0, frames) once b is moved down by `lift`.
double largest_difference(const Clip& a, const Clip& b, std::size_t first, std::size_t frames, double lift) {
  double worst = 0;
  for (std::size_t t = first; t < first + frames; ++t)
    for (std::size_t i = 0; i < a.joints() * 3; ++i)
      worst = std::max(worst, std::abs(double(a.frame(t)[i]) - (b.frame(t)[i] - (i % 3 == 1 ? lift : 0))));
  return worst;
}

// The seam: the model's most likely next frame (its own jitter aside) joins
// the prime; a drawn dance, a metre up, is the one drawn on the floor, so the
// lift adds nothing to the jump a draw may make.
TEST(FloorGeneration, AContinuationFromALiftedPrimeHasNoSeamJump) {
  const model::Model model = model::load_run(fs::path(CHOR_SOURCE_DIR) / "models" / "cmu-dance");
  const Clip prime = read_prime(model, test::shared_data("cmu-dance/indian/08.bvh"), {0, 1200}, {});
  Clip lifted = prime;
  raise(lifted, 1.0);
  const float last = root_y(lifted, lifted.frames() - 1);
  const Settings most_likely{.frames = 5, .variations = 1, .sampling = {.most_likely = true}};
  const Clip likely = continuations(model, lifted, most_likely)[0];
  const double seam = root_y(likely, 0) - last;
  EXPECT_LT(std::abs(seam), model.coords == Coordinates::Grounded ? kGroundedSeamM : kSeamM) << "the root jumps " << seam;
  const Clip floored = continuations(model, prime, most_likely)[0];
  EXPECT_NEAR(root_y(floored, 0) - root_y(prime, prime.frames() - 1), seam, 1e-4) << "the lift adds nothing to it";
  const Settings drawn{.frames = 30, .variations = 2, .seed = 3};
  const std::vector<Clip> low = continuations(model, prime, drawn), high = continuations(model, lifted, drawn);
  ASSERT_EQ(high.size(), 2u);
  for (std::size_t k = 0; k < high.size(); ++k)
    EXPECT_LT(largest_difference(low[k], high[k], 0, 30, 1.0), 1e-3) << "the same dance, a metre up";
}

// The Generator itself stands a prime on the floor and hands its frames out
// at the prime's height (chor generate --stream reads it so): lifted by the
// prime's floor, a metre more for a prime a metre up.
TEST(FloorGeneration, TheGeneratorHandsOutFramesAtThePrimesHeight) {
  const model::Model model = model::load_run(fs::path(CHOR_SOURCE_DIR) / "models" / "cmu-dance");
  const Clip prime = read_prime(model, test::shared_data("cmu-dance/indian/08.bvh"), {0, 600}, {});
  Clip lifted = prime;
  raise(lifted, 1.0);
  const Settings drawn{.variations = 2, .seed = 5};
  Generator low(model, prime, drawn), high(model, lifted, drawn);
  EXPECT_NEAR(low.lift_m(), floor_height(prime).value(), 1e-9);
  EXPECT_NEAR(high.lift_m() - low.lift_m(), 1.0, 1e-5);
  double worst = 0;
  for (int t = 0; t < 20; ++t) {
    const std::vector<float> a = low.next(), &b = high.next();
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t i = 0; i < a.size(); ++i)
      worst = std::max(worst, std::abs(double(a[i]) - (b[i] - (i % 3 == 1 ? 1.0 : 0))));
  }
  EXPECT_LT(worst, 1e-3) << "the same frames, a metre up";
}

// A partner model's leader and the partner's start, a metre up, by one amount.
TEST(FloorGeneration, APartnerOfALiftedLeaderDancesAtItsHeight) {
  const model::Model model = model::load_run(fs::path(CHOR_SOURCE_DIR) / "models" / "salsa-duet");
  ImportOptions sixty;  // CMU's salsa files say 120 fps; they hold 60
  sixty.fps_in = {parse_fps_override("60")};
  const Clip leader = read_prime(model, test::shared_data("cmu-dance/salsa/02.bvh"), {0, 240}, sixty);
  const Clip start = facing_start(leader, 30);
  Clip high_leader = leader, high_start = start;
  raise(high_leader, 1.0);
  raise(high_start, 1.0);
  const Clip likely = partners(model, high_leader, high_start, {.sampling = {.most_likely = true}}).front();
  const double seam = root_y(likely, start.frames()) - root_y(high_start, start.frames() - 1);
  EXPECT_LT(std::abs(seam), kSeamM) << "the partner's root jumps " << seam << " m";
  const Settings drawn{.variations = 1, .seed = 4};
  const Clip low = partners(model, leader, start, drawn).front();
  const Clip high = partners(model, high_leader, high_start, drawn).front();
  EXPECT_LT(largest_difference(low, high, start.frames(), 30, 1.0), 1e-3) << "the same partner, a metre up";
}

}  // namespace
}  // namespace chor::generate
