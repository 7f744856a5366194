// Stiff joints (the joints a dancer keeps straight) and the pose solver that
// keeps them straight: what --rigid generation builds its body from.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "motion/pose.hpp"

namespace chor {
namespace {

// A chain root -> shoulder -> elbow -> wrist -> tip, along x at rest.
Skeleton arm() {
  return {{"root", "shoulder", "elbow", "wrist", "tip"},
          {-1, 0, 1, 2, 3},
          {{0, 1, 0}, {0.2, 0, 0}, {0.3, 0, 0}, {0.25, 0, 0}, {0.1, 0, 0}}};
}

// Frames where the elbow bends by `elbow(t)` and the wrist by `wrist(t)` (radians, about z).
template <typename Elbow, typename Wrist>
Clip bending(std::size_t frames, Elbow elbow, Wrist wrist) {
  Clip c;
  c.name = "arm";
  c.skeleton = arm();
  for (std::size_t t = 0; t < frames; ++t) {
    double angle = 0, x = 0, y = 1;
    const double turn[5] = {0, 0, elbow(t), wrist(t), 0};
    for (std::size_t j = 0; j < 5; ++j) {
      if (j > 0) {
        angle += turn[j - 1];
        const double l = std::hypot(c.skeleton.rest_offsets[j][0], c.skeleton.rest_offsets[j][1]);
        x += l * std::cos(angle);
        y += l * std::sin(angle);
      }
      c.positions.insert(c.positions.end(), {static_cast<float>(x), static_cast<float>(y), 0.f});
    }
  }
  return c;
}

TEST(StiffJoints, AJointIsStiffWhenTheDistanceAcrossItHolds) {
  const Clip c = bending(60, [](std::size_t t) { return 1.5 * std::sin(0.2 * t); }, [](std::size_t) { return 0.0; });
  const std::vector<bool> stiff = stiff_joints(c);
  ASSERT_EQ(stiff.size(), 5u);
  EXPECT_FALSE(stiff[0]) << "the root has no parent";
  EXPECT_TRUE(stiff[1]) << "root-elbow holds: the shoulder does not turn here";
  EXPECT_FALSE(stiff[2]) << "the elbow bends";
  EXPECT_TRUE(stiff[3]) << "the wrist stays straight";
  EXPECT_FALSE(stiff[4]) << "a leaf has nothing to hold";
  EXPECT_EQ(stiff_joints(bending(20, [](std::size_t) { return 0.0; }, [](std::size_t) { return 0.0; })),
            std::vector<bool>(5, false))
      << "under 30 frames cannot tell";
}

// A short clip that flexes the wrist alone says it bends; pooled with the
// rest of the dance, where it stays straight, it is stiff.
TEST(StiffJoints, PooledClipsJudgeOverAllTheirFrames) {
  const Clip flexing = bending(40, [](std::size_t) { return 0.0; }, [](std::size_t t) { return t % 2 ? 1.0 : 0.0; });
  const Clip straight = bending(400, [](std::size_t) { return 0.0; }, [](std::size_t) { return 0.0; });
  EXPECT_FALSE(stiff_joints(flexing)[3]);
  EXPECT_TRUE(stiff_joints(straight)[3]);
  EXPECT_TRUE(stiff_joints(std::vector<const Clip*>{&flexing, &straight})[3]);
  EXPECT_TRUE(stiff_joints(std::vector<const Clip*>{}).empty());
}

// A stiff wrist keeps the elbow's rotation: however the frame bends it, the
// solved tip lies straight on from the forearm, at the rest distance.
TEST(PoseSolver, AStiffJointKeepsItsParentsRotation) {
  const Clip bent = bending(1, [](std::size_t) { return 0.5; }, [](std::size_t) { return 0.9; });
  const Skeleton s = arm();
  std::vector<bool> stiff(5, false);
  stiff[3] = true;
  PoseSolver free_solver(s, s.rest_offsets), stiff_solver(s, s.rest_offsets, stiff);
  free_solver.solve(bent.frame(0));
  stiff_solver.solve(bent.frame(0));
  auto distance = [](const Vec3& a, const Vec3& b) { return std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]); };
  EXPECT_NEAR(distance(stiff_solver.solved_position(2), stiff_solver.solved_position(4)), 0.35, 1e-9);
  EXPECT_LT(distance(free_solver.solved_position(2), free_solver.solved_position(4)), 0.33) << "free, it follows the bend";
  for (int j = 0; j < 5; ++j)
    EXPECT_NEAR(distance(free_solver.solved_position(j), Vec3{bent.frame(0)[3 * j], bent.frame(0)[3 * j + 1], 0}), 0,
                1e-6)
        << "an exact frame solves to itself, joint " << j;
}

}  // namespace
}  // namespace chor
