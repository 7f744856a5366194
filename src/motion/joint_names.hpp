// Reading a joint's name for what it means: which body part, which side,
// and whether it is a helper bone (twist, roll, share ...) beside the main
// joint of its chain. Names are split into words ("CC_Base_L_UpperarmTwist01"
// -> cc base l upperarm twist 01, "lShldrBend" -> l shldr bend), glued words
// are split by a dictionary ("leftupleg" -> left up leg), and the part comes
// from a vocabulary of body-part synonyms (thigh / upleg / upperleg, calf /
// shin / leg / lowerleg / knee, ...). rig_reading.hpp puts it on Kinect25.
#pragma once
#include <string>
#include <string_view>
#include <vector>

namespace chor {

enum class BodyPart {
  Unknown,
  Pelvis,
  Spine,
  Neck,
  Head,
  Clavicle,  // clavicle / collar / shoulder (a rig that has no upper arm word means its upper arm)
  UpperArm,
  ForeArm,
  Hand,  // the wrist joint
  Thumb,
  MiddleFinger,
  Finger,  // any other finger
  Thigh,
  Shin,
  Foot,  // the ankle joint
  Toe,
};

enum class Side { Centre, Left, Right };

struct JointMeaning {
  BodyPart part = BodyPart::Unknown;
  Side side = Side::Centre;
  bool helper = false;  // twist, roll, share, bulge, ik ...: never a chain's main joint
  bool end = false;     // an end site or tip ("Head_End", "Toe0Nub", "HeadTop")
  std::string word;     // the synonym that named the part, for --show-map ("calf")
};

// The words of a joint's name, lower case, without a namespace prefix.
std::vector<std::string> joint_name_words(std::string_view name);

JointMeaning read_joint_name(std::string_view name);

std::string_view part_name(BodyPart part);

}  // namespace chor
