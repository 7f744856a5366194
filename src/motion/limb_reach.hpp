// Two-bone inverse kinematics: a limb (hip-knee-ankle, shoulder-elbow-wrist)
// bent so its end joint comes to a target, every bone keeping its length.
// Planted feet (motion/foot_plant) and partners' held hands
// (generate/hand_hold) bend legs and arms with it.
#pragma once
#include <vector>

namespace chor {

// Moves `end` of the limb top -> middle -> end in `frame` ([joints * 3]
// positions) to `target`, or as near as the limb reaches, and swings
// `middle` in the plane it was in (its side of the top-to-target line, as
// it was). The joints in `below` (a hand's, a foot's) move with `end`. The
// top joint stays. A limb with a bone of no length, or straight (no side to
// swing to), is left as it is; returns whether it moved.
bool reach_two_bone(float* frame, int top, int middle, int end, const std::vector<int>& below, const double target[3]);

}  // namespace chor
