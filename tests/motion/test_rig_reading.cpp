// Rigs outside the conventions' tables, put on Kinect25 by what their joint
// names mean (issue 33): Reallusion CC, 3ds Max Biped, DAZ Genesis, VRM and
// Unreal's mannequin, each written on the shared body with its own helper
// bones, every key joint checked in every frame against its source joint.
#include <gtest/gtest.h>

#include <cctype>
#include <fstream>
#include <random>
#include <sstream>

#include "common/errors.hpp"
#include "motion/joint_names.hpp"
#include "motion/rig_reading.hpp"
#include "rig_writer.hpp"

namespace chor {
namespace {

using namespace rig_test;

TEST(JointNames, WordsSplitAtSeparatorsCaseAndDigitsAndByTheDictionary) {
  using V = std::vector<std::string>;
  EXPECT_EQ(joint_name_words("CC_Base_L_UpperarmTwist01"), (V{"cc", "base", "l", "upper", "arm", "twist", "01"}));
  EXPECT_EQ(joint_name_words("lShldrBend"), (V{"l", "shldr", "bend"}));
  EXPECT_EQ(joint_name_words("Bip01 L Thigh"), (V{"bip", "01", "l", "thigh"}));
  EXPECT_EQ(joint_name_words("LThigh"), (V{"l", "thigh"}));
  EXPECT_EQ(joint_name_words("mixamorig:leftupleg"), (V{"left", "up", "leg"}));
  EXPECT_EQ(joint_name_words("thighl"), (V{"thigh", "l"}));
  EXPECT_EQ(joint_name_words("J_Bip_C_UpperChest"), (V{"j", "bip", "c", "upper", "chest"}));
}

TEST(JointNames, PartsSidesAndHelpers) {
  struct Case {
    const char* name;
    BodyPart part;
    Side side;
    bool helper;
  };
  const Case cases[] = {{"CC_Base_L_Thigh", BodyPart::Thigh, Side::Left, false},
                        {"CC_Base_R_CalfTwist02", BodyPart::Shin, Side::Right, true},
                        {"CC_Base_L_ElbowShareBone", BodyPart::ForeArm, Side::Left, true},
                        {"Bip01 R Calf", BodyPart::Shin, Side::Right, false},
                        {"lShldrBend", BodyPart::UpperArm, Side::Left, false},
                        {"rForearmTwist", BodyPart::ForeArm, Side::Right, true},
                        {"J_Bip_L_LowerLeg", BodyPart::Shin, Side::Left, false},
                        {"J_Bip_R_UpperLeg", BodyPart::Thigh, Side::Right, false},
                        {"upperarm_twist_01_l", BodyPart::UpperArm, Side::Left, true},
                        {"ik_foot_r", BodyPart::Foot, Side::Right, true},
                        {"mixamorig:LeftUpLeg", BodyPart::Thigh, Side::Left, false},
                        {"mixamorig:RightLeg", BodyPart::Shin, Side::Right, false},
                        {"LeftHandMiddle1", BodyPart::MiddleFinger, Side::Left, false},
                        {"SpineMid", BodyPart::Spine, Side::Centre, false},
                        {"CC_Base_Hip", BodyPart::Pelvis, Side::Centre, false},
                        {"HipLeft", BodyPart::Thigh, Side::Left, false},
                        {"CC_Base_JawRoot", BodyPart::Unknown, Side::Centre, false},
                        {"upper_arm.R", BodyPart::UpperArm, Side::Right, false},
                        {"hand_r", BodyPart::Hand, Side::Right, false},
                        {"b017", BodyPart::Unknown, Side::Centre, false}};
  for (const Case& c : cases) {
    const JointMeaning m = read_joint_name(c.name);
    EXPECT_EQ(part_name(m.part), part_name(c.part)) << c.name;
    EXPECT_EQ(static_cast<int>(m.side), static_cast<int>(c.side)) << c.name;
    EXPECT_EQ(m.helper, c.helper) << c.name;
  }
  EXPECT_TRUE(read_joint_name("Bip01 HeadNub").end);
  EXPECT_TRUE(read_joint_name("HeadTop_End").end);
}

// The key joints of issue 33 (shoulders, elbows, wrists, hips, knees, ankles) on their source joints.
void expect_limbs_on(const Imported& im, const std::map<std::string, std::string>& on) {
  for (const auto& [target, source] : on) expect_on(im, target, {source});
}

// The key joints' sources on a rig whose sided names are `pattern` ('*' the side).
std::map<std::string, std::string> limbs(const std::map<std::string, std::string>& patterns, const std::string& left,
                                         const std::string& right) {
  std::map<std::string, std::string> out;
  for (const auto& [kinect, pattern] : patterns)
    for (const auto& [side, spelling] : {std::pair{"Left", left}, std::pair{"Right", right}}) {
      std::string name = pattern;
      name.replace(name.find('*'), 1, spelling);
      out[kinect + side] = name;
    }
  return out;
}

Rig reallusion_cc() {
  return with_sides({{"floor", "CC_Base_BoneRoot"},
                     {"hips", "CC_Base_Hip"},
                     {"pelvis", "CC_Base_Pelvis"},
                     {"spine", "CC_Base_Waist"},
                     {"spine2", "CC_Base_Spine01"},
                     {"chest", "CC_Base_Spine02"},
                     {"neck", "CC_Base_NeckTwist01"},
                     {"neck2", "CC_Base_NeckTwist02"},
                     {"head", "CC_Base_Head"},
                     {"jaw", "CC_Base_JawRoot"}},
                    {{"clavicle", "CC_Base_*_Clavicle"},
                     {"upperarm", "CC_Base_*_Upperarm"},
                     {"upperarm_twist", "CC_Base_*_UpperarmTwist01"},
                     {"forearm", "CC_Base_*_Forearm"},
                     {"forearm_twist", "CC_Base_*_ForearmTwist01"},
                     {"hand", "CC_Base_*_Hand"},
                     {"middle1", "CC_Base_*_Mid1"},
                     {"middle_tip", "CC_Base_*_Mid3"},
                     {"thumb_tip", "CC_Base_*_Thumb1"},
                     {"thigh", "CC_Base_*_Thigh"},
                     {"thigh_twist", "CC_Base_*_ThighTwist01"},
                     {"shin", "CC_Base_*_Calf"},
                     {"calf_twist", "CC_Base_*_CalfTwist01"},
                     {"foot", "CC_Base_*_Foot"},
                     {"toe", "CC_Base_*_ToeBase"}},
                    "L", "R");
}

TEST(RigReading, ReallusionCharacterCreator) {
  const test::TempDir dir;
  const Imported im = import_rig(dir, reallusion_cc());
  EXPECT_EQ(im.map.map.name, "by meaning");
  expect_synthesised(im, {});
  expect_limbs_on(im, limbs({{"Shoulder", "CC_Base_*_Upperarm"},
                             {"Elbow", "CC_Base_*_Forearm"},
                             {"Wrist", "CC_Base_*_Hand"},
                             {"Hip", "CC_Base_*_Thigh"},
                             {"Knee", "CC_Base_*_Calf"},
                             {"Ankle", "CC_Base_*_Foot"},
                             {"Foot", "CC_Base_*_ToeBase"},
                             {"Hand", "CC_Base_*_Mid1"},
                             {"HandTip", "CC_Base_*_Mid3"},
                             {"Thumb", "CC_Base_*_Thumb1"}},
                            "L", "R"));
  expect_on(im, "SpineBase", {"CC_Base_Pelvis"});  // where the legs hang, not the floor's BoneRoot
  expect_on(im, "SpineMid", {"CC_Base_Spine01"});
  expect_on(im, "SpineShoulder", {"CC_Base_L_Clavicle", "CC_Base_R_Clavicle"});
  expect_on(im, "Neck", {"CC_Base_NeckTwist01"});  // a twist word, but the rig's only neck
  expect_on(im, "Head", {"CC_Base_Head"});
}

Rig max_biped() {
  return with_sides({{"hips", "Bip01"},
                     {"pelvis", "Bip01 Pelvis"},
                     {"spine", "Bip01 Spine"},
                     {"spine2", "Bip01 Spine1"},
                     {"chest", "Bip01 Spine2"},
                     {"neck", "Bip01 Neck"},
                     {"head", "Bip01 Head"},
                     {"head_top", "Bip01 HeadNub"}},
                    {{"clavicle", "Bip01 * Clavicle"},
                     {"upperarm", "Bip01 * UpperArm"},
                     {"forearm", "Bip01 * Forearm"},
                     {"hand", "Bip01 * Hand"},
                     {"middle1", "Bip01 * Finger2"},
                     {"middle_tip", "Bip01 * Finger2Nub"},
                     {"thigh", "Bip01 * Thigh"},
                     {"shin", "Bip01 * Calf"},
                     {"foot", "Bip01 * Foot"},
                     {"toe", "Bip01 * Toe0"},
                     {"toe_tip", "Bip01 * Toe0Nub"}},
                    "L", "R");
}

TEST(RigReading, MaxBipedNamesWithSpaces) {
  const test::TempDir dir;
  const Rig rig = max_biped();
  const Imported im = import_rig(dir, rig);
  EXPECT_EQ(im.map.map.name, "by meaning");
  // Biped numbers its fingers: the palm and thumb come from the forearm's line.
  expect_synthesised(im, {"HandLeft", "HandRight", "HandTipLeft", "ThumbLeft", "HandTipRight", "ThumbRight"});
  expect_limbs_on(im, limbs({{"Shoulder", "Bip01 * UpperArm"},
                             {"Elbow", "Bip01 * Forearm"},
                             {"Wrist", "Bip01 * Hand"},
                             {"Hip", "Bip01 * Thigh"},
                             {"Knee", "Bip01 * Calf"},
                             {"Ankle", "Bip01 * Foot"},
                             {"Foot", "Bip01 * Toe0"}},
                            "L", "R"));
  expect_on(im, "SpineBase", {"Bip01 Pelvis"});
  expect_on(im, "Head", {"Bip01 Head", "Bip01 HeadNub"});
}

Rig daz_genesis() {
  return with_sides({{"hips", "hip"},
                     {"pelvis", "pelvis"},
                     {"spine", "abdomenLower"},
                     {"spine2", "abdomenUpper"},
                     {"chest", "chestLower"},
                     {"neck", "neckLower"},
                     {"neck2", "neckUpper"},
                     {"head", "head"},
                     {"head_top", "end!"}},
                    {{"clavicle", "*Collar"},
                     {"upperarm", "*ShldrBend"},
                     {"shldr_twist", "*ShldrTwist"},
                     {"forearm", "*ForearmBend"},
                     {"forearm_twist_in", "*ForearmTwist"},
                     {"hand", "*Hand"},
                     {"middle1", "*Mid1"},
                     {"middle_tip", "*Mid3"},
                     {"thumb_tip", "*Thumb1"},
                     {"thigh", "*ThighBend"},
                     {"thigh_twist", "*ThighTwist"},
                     {"shin", "*Shin"},
                     {"foot", "*Foot"},
                     {"toe", "*Toe"}},
                    "l", "r");
}

TEST(RigReading, DazGenesisTwistBonesOnTheChain) {
  const test::TempDir dir;
  const Rig rig = daz_genesis();
  const Imported im = import_rig(dir, rig);
  EXPECT_EQ(im.map.map.name, "by meaning");
  expect_synthesised(im, {});
  expect_limbs_on(im, limbs({{"Shoulder", "*ShldrBend"},
                             {"Elbow", "*ForearmBend"},
                             {"Wrist", "*Hand"},
                             {"Hip", "*ThighBend"},
                             {"Knee", "*Shin"},
                             {"Ankle", "*Foot"},
                             {"Foot", "*Toe"}},
                            "l", "r"));
  expect_on(im, "SpineBase", {"pelvis"});
  expect_on(im, "Neck", {"neckLower"});
  expect_on(im, "Head", {"head", "head_End"});
  expect_on(im, "SpineShoulder", {"lCollar", "rCollar"});
}

Rig vrm() {
  return with_sides({{"hips", "J_Bip_C_Hips"},
                     {"spine", "J_Bip_C_Spine"},
                     {"spine2", "J_Bip_C_Chest"},
                     {"chest", "J_Bip_C_UpperChest"},
                     {"neck", "J_Bip_C_Neck"},
                     {"head", "J_Bip_C_Head"}},
                    {{"clavicle", "J_Bip_*_Shoulder"},
                     {"upperarm", "J_Bip_*_UpperArm"},
                     {"forearm", "J_Bip_*_LowerArm"},
                     {"hand", "J_Bip_*_Hand"},
                     {"middle1", "J_Bip_*_Middle1"},
                     {"middle_tip", "J_Bip_*_Middle3"},
                     {"thumb_tip", "J_Bip_*_Thumb3"},
                     {"thigh", "J_Bip_*_UpperLeg"},
                     {"shin", "J_Bip_*_LowerLeg"},
                     {"foot", "J_Bip_*_Foot"},
                     {"toe", "J_Bip_*_ToeBase"}},
                    "L", "R");
}

TEST(RigReading, Vrm) {
  const test::TempDir dir;
  const Rig rig = vrm();
  const Imported im = import_rig(dir, rig);
  EXPECT_EQ(im.map.map.name, "by meaning");
  expect_synthesised(im, {});
  expect_limbs_on(im, limbs({{"Shoulder", "J_Bip_*_UpperArm"},
                             {"Elbow", "J_Bip_*_LowerArm"},
                             {"Wrist", "J_Bip_*_Hand"},
                             {"Hip", "J_Bip_*_UpperLeg"},
                             {"Knee", "J_Bip_*_LowerLeg"},
                             {"Ankle", "J_Bip_*_Foot"}},
                            "L", "R"));
  expect_on(im, "SpineBase", {"J_Bip_C_Hips"});
  expect_on(im, "SpineShoulder", {"J_Bip_L_Shoulder", "J_Bip_R_Shoulder"});
}

Rig unreal_mannequin() {
  return with_sides({{"floor", "root"},
                     {"hips", "pelvis"},
                     {"spine", "spine_01"},
                     {"spine2", "spine_02"},
                     {"chest", "spine_03"},
                     {"neck", "neck_01"},
                     {"head", "head"},
                     {"ik_foot_root", "ik_foot_root"}},
                    {{"clavicle", "clavicle_*"},
                     {"upperarm", "upperarm_*"},
                     {"upperarm_twist", "upperarm_twist_01_*"},
                     {"forearm", "lowerarm_*"},
                     {"forearm_twist", "lowerarm_twist_01_*"},
                     {"hand", "hand_*"},
                     {"middle1", "middle_01_*"},
                     {"middle_tip", "middle_03_*"},
                     {"thumb_tip", "thumb_01_*"},
                     {"thigh", "thigh_*"},
                     {"thigh_twist", "thigh_twist_01_*"},
                     {"shin", "calf_*"},
                     {"calf_twist", "calf_twist_01_*"},
                     {"foot", "foot_*"},
                     {"toe", "ball_*"},
                     {"ik_foot", "ik_foot_*"}},
                    "l", "r");
}

TEST(RigReading, UnrealMannequinWithTwistAndIkBones) {
  const test::TempDir dir;
  const Rig rig = unreal_mannequin();
  const Imported im = import_rig(dir, rig);
  expect_limbs_on(im, limbs({{"Shoulder", "upperarm_*"},
                             {"Elbow", "lowerarm_*"},
                             {"Wrist", "hand_*"},
                             {"Hip", "thigh_*"},
                             {"Knee", "calf_*"},
                             {"Ankle", "foot_*"}},
                            "l", "r"));
  expect_on(im, "SpineBase", {"pelvis"});
}

TEST(RigReading, ALeftArmOnTheRightIsReportedNotUsed) {
  const test::TempDir dir;
  Rig rig = reallusion_cc();
  for (const char* part : {"clavicle", "upperarm", "upperarm_twist", "forearm", "forearm_twist", "hand"})
    std::swap(rig[std::string(part) + "_l"], rig[std::string(part) + "_r"]);
  BvhWriter w(rig);
  const auto file = dir.file("swapped.bvh", w.write());
  const std::string message = test::expect_input_error([&] { import_clip(file, {}); }, file.string(), "skeleton");
  EXPECT_NE(message.find("'CC_Base_L_Upperarm' is named for the left side (ShoulderLeft) but lies 17 cm to the "
                         "body's right"),
            std::string::npos)
      << message;
  EXPECT_NE(message.find("--joint-map"), std::string::npos) << message;
}

TEST(RigReading, ShowMapSaysWhyAndHowSure) {
  const test::TempDir dir;
  const Rig rig = reallusion_cc();
  BvhWriter w(rig);
  const auto file = dir.file("cc.bvh", w.write());
  const test::CliResult r =
      test::run_chor(fmt::format("import {} -o {} --show-map --fps 0", file.string(), (dir.path / "corpus").string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("joint map 'by meaning': 25 of 25 Kinect joints by name"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("KneeLeft       <- CC_Base_L_Calf"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("0.90 (synonym 'calf')"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("SpineBase      <- CC_Base_Pelvis"), std::string::npos) << r.output;
}

// ---------------------------------------------------------------- random rigs

// One random spelling of the shared body: a synonym for each part, one side
// form and case for the rig, a namespace prefix, and helper bones beside the
// limbs (twist, roll, share, bulge, numbered duplicates).
struct RandomRig {
  Rig rig;
  std::vector<RigPart> helpers;
  bool has_forearms = true;  // one rig in ten has none (its hands on its upper arms): that must be refused
};

RandomRig random_rig(std::mt19937& rng) {
  auto pick = [&](const std::vector<std::string>& from) {
    return from[std::uniform_int_distribution<std::size_t>(0, from.size() - 1)(rng)];
  };
  const std::map<std::string, std::vector<std::string>> centre = {
      {"hips", {"Hips", "Pelvis", "Root"}},     {"spine", {"Spine", "Waist", "Abdomen"}},
      {"spine2", {"Spine1", "AbdomenUpper"}},   {"chest", {"Chest", "UpperChest", "Spine2"}},
      {"neck", {"Neck"}},                       {"head", {"Head"}}};
  const std::map<std::string, std::vector<std::string>> sided = {
      {"clavicle", {"Clavicle", "Collar", "Shoulder"}}, {"upperarm", {"UpperArm", "Arm", "Shldr", "Upper_Arm"}},
      {"forearm", {"ForeArm", "LowerArm", "Elbow"}},    {"hand", {"Hand", "Wrist"}},
      {"thigh", {"Thigh", "UpLeg", "UpperLeg"}},        {"shin", {"Calf", "Shin", "Leg", "LowerLeg", "Knee"}},
      {"foot", {"Foot", "Ankle"}},                      {"toe", {"Toe", "ToeBase", "Ball"}}};
  const int form = std::uniform_int_distribution<int>(0, 7)(rng);
  const int letter_case = std::uniform_int_distribution<int>(0, 2)(rng);  // as written, lower, upper
  const std::string prefix = pick({"", "", "mixamorig:", "Armature|", "CC_Base_", "rig_"});
  auto spelled = [&](std::string name) {
    for (char& c : name) {
      const auto u = static_cast<unsigned char>(c);
      c = static_cast<char>(letter_case == 1 ? std::tolower(u) : letter_case == 2 ? std::toupper(u) : u);
    }
    return prefix + name;
  };
  auto with_side = [&](const std::string& word, bool left) {
    const std::string L = left ? "L" : "R", side = left ? "Left" : "Right", l = left ? "l" : "r";
    switch (form) {
      case 0: return word + "_" + L;
      case 1: return L + "_" + word;
      case 2: return side + word;
      case 3: return word + side;
      case 4: return l + word;
      case 5: return word + "." + L;
      case 6: return word + "_" + l;
      default: return "Bip01 " + L + " " + word;
    }
  };
  RandomRig out;
  std::map<std::string, std::string> words;
  for (const auto& [key, from] : centre) out.rig[key] = spelled(pick(from));
  for (const auto& [key, from] : sided) {
    words[key] = pick(from);
    for (bool left : {true, false}) out.rig[key + (left ? "_l" : "_r")] = spelled(with_side(words[key], left));
  }
  const int extra = std::uniform_int_distribution<int>(0, 6)(rng);
  for (int i = 0; i < extra; ++i) {
    const std::string key = pick({"upperarm", "forearm", "hand", "thigh", "shin", "foot"});
    const std::string helper = pick({"Twist", "Roll", "ShareBone", "Bulge", "Twist01", "_twist_02", "1", ".001"});
    for (bool left : {true, false}) {
      const std::string part = fmt::format("helper{}_{}", i, left ? "l" : "r");
      out.helpers.push_back({part, key + (left ? "_l" : "_r"), left ? 4.0 : -4.0, -2.0, 1.0});
      out.rig[part] = spelled(with_side(words[key] + helper, left));
    }
  }
  if (std::uniform_int_distribution<int>(0, 9)(rng) == 0) {
    out.has_forearms = false;
    out.rig.erase("forearm_l");
    out.rig.erase("forearm_r");
  }
  return out;
}

TEST(RigReading, RandomRenamingsAndHelperBonesMapRightOrSayWhy) {
  const test::TempDir dir;
  std::mt19937 rng(33);
  int mapped = 0, refused = 0, without_forearms = 0;
  const char* keys[][2] = {{"Shoulder", "upperarm"}, {"Elbow", "forearm"}, {"Wrist", "hand"},
                           {"Hip", "thigh"},         {"Knee", "shin"},     {"Ankle", "foot"}};
  for (int trial = 0; trial < 150; ++trial) {
    const RandomRig r = random_rig(rng);
    without_forearms += !r.has_forearms;
    BvhWriter w(r.rig);
    w.parts.insert(w.parts.end(), r.helpers.begin(), r.helpers.end());
    const auto file = dir.file(fmt::format("random{}.bvh", trial), w.write());
    try {
      ImportOptions keep;
      keep.fps = 0;
      keep.keep_height = true;
      Imported im{read_bvh(file), {}, {}};
      im.kinect = import_clip(file, keep, &im.map);
      for (const auto& [kinect, key] : keys)
        for (const auto& [side, s] : {std::pair{"Left", "_l"}, std::pair{"Right", "_r"}})
          expect_on(im, std::string(kinect) + side, {r.rig.at(std::string(key) + s)});
      ++mapped;
      EXPECT_TRUE(r.has_forearms) << "trial " << trial << ": a rig without forearms was mapped";
      if (::testing::Test::HasFailure()) {
        ADD_FAILURE() << "trial " << trial << ":\n" << describe(im.map);
        return;
      }
    } catch (const InputError& e) {
      EXPECT_EQ(e.field(), "skeleton") << e.what();
      EXPECT_NE(std::string(e.what()).find("--joint-map"), std::string::npos) << e.what();
      ++refused;
    }
  }
  // Every spelling here says what each joint is: each whole rig maps, and each rig without forearms is refused.
  EXPECT_GT(without_forearms, 5);
  EXPECT_EQ(refused, without_forearms);
  EXPECT_EQ(mapped, 150 - without_forearms);
}

// ---------------------------------------------------------------- rigs whose names say nothing

// `rig` with each joint named by its number in the body's order ("b001" ...).
Rig numbered(const Rig& rig) {
  Rig out;
  int n = 0;
  for (const RigPart& p : body())
    if (rig.count(p.key)) out[p.key] = rig.at(p.key).ends_with("!") ? rig.at(p.key) : fmt::format("b{:03d}", ++n);
  return out;
}

// Every key joint of `a` within `metres` of `b`'s, in every frame.
void expect_key_joints_within(const Clip& a, const Clip& b, double metres, const std::string& map) {
  ASSERT_EQ(a.frames(), b.frames());
  for (const char* joint : {"Shoulder", "Elbow", "Wrist", "Hip", "Knee", "Ankle"})
    for (const char* side : {"Left", "Right"}) {
      const std::size_t k = *kinect25_skeleton().find(std::string(joint) + side);
      double worst = 0;
      for (std::size_t f = 0; f < a.frames(); ++f) {
        double d = 0;
        for (int c = 0; c < 3; ++c) d += std::pow(a.frame(f)[k * 3 + c] - b.frame(f)[k * 3 + c], 2);
        worst = std::max(worst, std::sqrt(d));
      }
      EXPECT_LT(worst, metres) << joint << side << "\n" << map;
    }
}

// The numbered rig's key joints within 3 cm of the named rig's, in every frame.
void expect_numbered_as_named(const Rig& rig) {
  const test::TempDir dir;
  const Imported named = import_rig(dir, rig), plain = import_rig(dir, numbered(rig));
  EXPECT_EQ(plain.map.map.name, "by structure") << describe(plain.map);
  expect_key_joints_within(plain.kinect, named.kinect, 0.03, describe(plain.map));
}

Rig mixamo_full() {
  return with_sides({{"hips", "Hips"}, {"spine", "Spine"}, {"spine2", "Spine1"}, {"chest", "Spine2"},
                     {"neck", "Neck"}, {"head", "Head"}, {"head_top", "HeadTop_End"}},
                    {{"clavicle", "*Shoulder"}, {"upperarm", "*Arm"}, {"forearm", "*ForeArm"}, {"hand", "*Hand"},
                     {"middle1", "*HandMiddle1"}, {"middle_tip", "*HandMiddle4"}, {"thumb_tip", "*HandThumb4"},
                     {"thigh", "*UpLeg"}, {"shin", "*Leg"}, {"foot", "*Foot"}, {"toe", "*ToeBase"},
                     {"toe_tip", "*Toe_End"}},
                    "Left", "Right");
}

TEST(RigStructure, ANumberedRigMapsAsItsNamedSelf) { expect_numbered_as_named(mixamo_full()); }

TEST(RigStructure, ANumberedRigWithTwistBonesBesideItsLimbs) { expect_numbered_as_named(reallusion_cc()); }

TEST(RigStructure, ANumberedRigWithTwistBonesOnItsChains) {
  Rig rig = mixamo_full();
  for (const char* side : {"_l", "_r"}) {
    rig[std::string("shldr_twist") + side] = std::string("ArmTwist") + side;
    rig[std::string("forearm_twist_in") + side] = std::string("ForeArmTwist") + side;
  }
  expect_numbered_as_named(rig);
}

TEST(RigStructure, NoToesNoFacing) {
  const test::TempDir dir;
  Rig rig = numbered(mixamo_full());
  rig.erase("toe_l"), rig.erase("toe_r"), rig.erase("toe_tip_l"), rig.erase("toe_tip_r");
  BvhWriter w(rig);
  const auto file = dir.file("numbered.bvh", w.write());
  const std::string message = test::expect_input_error([&] { import_clip(file, {}); }, file.string(), "skeleton");
  EXPECT_NE(message.find("its feet have no toe joints"), std::string::npos) << message;
}

// A recording's own file with every joint renamed by number ("b001" ...): what the names said must come back
// from the structure alone.
TEST(RigStructure, ACmuRecordingWithNumberedJointsMapsAsItsNamedSelf) {
  const test::TempDir dir;
  const auto original = test::shared_data("cmu-dance/standard.bvh");
  std::ifstream in(original);
  std::stringstream text;
  text << in.rdbuf();
  std::string bvh = text.str(), renamed;
  std::istringstream lines(bvh.substr(0, bvh.find("MOTION")));
  int n = 0;
  for (std::string line; std::getline(lines, line);) {
    const auto at = line.find_first_not_of(" \t");
    const bool joint = at != std::string::npos && (line.compare(at, 5, "ROOT ") == 0 || line.compare(at, 6, "JOINT ") == 0);
    renamed += joint ? line.substr(0, line.find(' ', at) + 1) + fmt::format("b{:03d}", ++n) : line;
    renamed += "\n";
  }
  ASSERT_GT(n, 30);
  const auto numbered_file = dir.file("numbered.bvh", renamed + bvh.substr(bvh.find("MOTION")));
  ImportOptions keep;
  keep.fps = 0;
  MapChoice named_map, plain_map;
  const Clip named = import_clip(original, keep, &named_map), plain = import_clip(numbered_file, keep, &plain_map);
  EXPECT_EQ(plain_map.map.name, "by structure");
  expect_key_joints_within(plain, named, 0.03, describe(plain_map));
}

TEST(RigStructure, RandomHelperBonesOnNumberedRigsMapAsTheirNamedSelves) {
  std::mt19937 rng(34);
  const std::vector<std::string> optional = {"floor", "pelvis", "neck2", "jaw", "upperarm_twist", "shldr_twist",
                                             "forearm_twist", "forearm_twist_in", "thigh_twist", "calf_twist"};
  for (int trial = 0; trial < 40; ++trial) {
    Rig rig = mixamo_full();
    for (const std::string& key : optional) {
      if (std::uniform_int_distribution<int>(0, 1)(rng) == 0) continue;
      if (key == "floor" || key == "pelvis" || key == "neck2" || key == "jaw")
        rig[key] = "Extra" + key;
      else
        for (const char* side : {"_l", "_r"}) rig[key + side] = "Twist" + key + side;
    }
    SCOPED_TRACE(fmt::format("trial {}", trial));
    expect_numbered_as_named(rig);
    if (::testing::Test::HasFailure()) return;
  }
}

// What a newcomer does with such a file: continue it with the shipped model and draw it, with no map.
TEST(RigStructure, EachRigGeneratesAndRendersWithNoMap) {
  const test::TempDir dir;
  const std::vector<std::pair<std::string, Rig>> rigs = {
      {"reallusion", reallusion_cc()}, {"biped", max_biped()},        {"daz", daz_genesis()},
      {"vrm", vrm()},                  {"unreal", unreal_mannequin()}, {"numbered", numbered(mixamo_full())}};
  for (const auto& [name, rig] : rigs) {
    BvhWriter w(rig);
    const auto prime = dir.file(name + ".bvh", w.write(12));
    const auto out = dir.path / name;
    const test::CliResult g = test::run_chor(fmt::format("generate --model {}/models/cmu-dance --prime {} --frames 10 -o {}",
                                                         CHOR_SOURCE_DIR, prime.string(), out.string()));
    ASSERT_EQ(g.exit_code, 0) << name << ": " << g.output;
    EXPECT_TRUE(std::filesystem::exists(out / "generate.json")) << g.output;
    // The prime on Kinect25 as import puts it, then the continuation, drawn side by side.
    const test::CliResult i = test::run_chor(fmt::format("import {} -o {} --fps 0", prime.string(), (out / "corpus").string()));
    ASSERT_EQ(i.exit_code, 0) << name << ": " << i.output;
    const test::CliResult r = test::run_chor(fmt::format("render {} {} -o {} --sheet 4 --size 320x240",
                                                         (out / (name + "-var1.json")).string(), prime.string(),
                                                         (out / "sheet.png").string()));
    ASSERT_EQ(r.exit_code, 0) << name << ": " << r.output;
    EXPECT_GT(std::filesystem::file_size(out / "sheet.png"), 1000u) << r.output;
  }
}

TEST(RigReading, AnUndecidedRigGetsTheMapToWrite) {
  const test::TempDir dir;
  Rig rig = reallusion_cc();
  rig.erase("forearm_l"), rig.erase("forearm_r"), rig.erase("forearm_twist_l"), rig.erase("forearm_twist_r");
  BvhWriter w(rig);
  const auto file = dir.file("no-forearms.bvh", w.write());
  const std::string message = test::expect_input_error([&] { import_clip(file, {}); }, file.string(), "skeleton");
  EXPECT_NE(message.find("no joint reads as a left forearm or elbow"), std::string::npos) << message;
  EXPECT_NE(message.find("\"ShoulderLeft\": \"CC_Base_L_Upperarm\", \"ShoulderRight\": \"CC_Base_R_Upperarm\", "
                         "\"ElbowLeft\": \"?\", \"ElbowRight\": \"?\""),
            std::string::npos)
      << message;
  EXPECT_NE(message.find("give --joint-map FILE.json (for this rig: {\"SpineBase\": \"CC_Base_Pelvis\""),
            std::string::npos)
      << message;
}

TEST(RigReading, TheStructureChecksTheNames) {
  // "lForearm" names the twist bone 9 cm past the elbow; the elbow itself has a name that says nothing.
  const test::TempDir dir;
  Rig rig = with_sides({{"hips", "hip"}, {"pelvis", "pelvis"}, {"spine", "abdomenLower"}, {"chest", "chestLower"},
                        {"neck", "neck"}, {"head", "head"}},
                       {{"clavicle", "*Collar"}, {"upperarm", "*ShldrBend"}, {"forearm", "*Joint7"},
                        {"forearm_twist_in", "*Forearm"}, {"hand", "*Hand"}, {"middle1", "*Mid1"},
                        {"middle_tip", "*Mid3"}, {"thigh", "*ThighBend"}, {"shin", "*Shin"}, {"foot", "*Foot"},
                        {"toe", "*Toe"}},
                       "l", "r");
  const Imported im = import_rig(dir, rig);
  expect_on(im, "ElbowLeft", {"lForearm"});  // the names' choice stands ...
  const std::string map = describe(im.map);
  EXPECT_NE(map.find("0.60 (synonym 'forearm'; the structure says lJoint7)"), std::string::npos) << map;  // ... less sure
  EXPECT_NE(map.find("0.90 (synonym 'shldr')"), std::string::npos) << map;
}

}  // namespace
}  // namespace chor
