// Automatic joint maps: one small BVH per naming convention, written here on
// one human-shaped skeleton (only the names and which joints exist differ),
// each checked to put Kinect's key joints on the source joints they name.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "motion/bvh.hpp"
#include "motion/import.hpp"
#include "motion/joint_conventions.hpp"
#include "rig_writer.hpp"
#include "test_util.hpp"

namespace chor {
namespace {

using namespace rig_test;

TEST(JointConventions, CmuRecordingsMapAsBefore) {
  const Clip cmu = read_bvh(test::shared_data("cmu-dance/standard.bvh"));
  const MapChoice choice = kinect25_map_for(cmu.skeleton, "standard.bvh");
  EXPECT_EQ(choice.map.name, "cmu");
  EXPECT_EQ(choice.by_name, 25);
  EXPECT_TRUE(choice.synthesised.empty());
  std::map<std::string, std::vector<std::string>> sources;
  for (const MappedJoint& m : choice.map.targets) {
    sources[m.target] = m.sources;
    std::sort(sources[m.target].begin(), sources[m.target].end());
  }
  EXPECT_EQ(sources["ElbowLeft"], std::vector<std::string>{"lForeArm"});
  EXPECT_EQ(sources["FootRight"], std::vector<std::string>{"rFoot_End"});
  EXPECT_EQ(sources["Head"], (std::vector<std::string>{"leftEye", "rightEye"}));
  EXPECT_EQ(sources["SpineShoulder"], (std::vector<std::string>{"lCollar", "rCollar"}));
}

TEST(JointConventions, Mixamo) {
  const test::TempDir dir;
  const Rig rig = with_sides({{"hips", "mixamorig:Hips"},
                              {"spine", "mixamorig:Spine"},
                              {"spine2", "mixamorig:Spine1"},
                              {"chest", "mixamorig:Spine2"},
                              {"neck", "mixamorig:Neck"},
                              {"head", "mixamorig:Head"},
                              {"head_top", "mixamorig:HeadTop_End"}},
                             {{"clavicle", "mixamorig:*Shoulder"},
                              {"upperarm", "mixamorig:*Arm"},
                              {"forearm", "mixamorig:*ForeArm"},
                              {"hand", "mixamorig:*Hand"},
                              {"middle1", "mixamorig:*HandMiddle1"},
                              {"middle_tip", "mixamorig:*HandMiddle4"},
                              {"thumb_tip", "mixamorig:*HandThumb4"},
                              {"thigh", "mixamorig:*UpLeg"},
                              {"shin", "mixamorig:*Leg"},
                              {"foot", "mixamorig:*Foot"},
                              {"toe", "mixamorig:*ToeBase"},
                              {"toe_tip", "mixamorig:*Toe_End"}},
                             "Left", "Right");
  const Imported im = import_rig(dir, rig);
  EXPECT_EQ(im.map.map.name, "mixamo");
  expect_synthesised(im, {});
  expect_on(im, "SpineBase", {"mixamorig:Hips"});
  expect_on(im, "SpineMid", {"mixamorig:Spine1"});
  expect_on(im, "Head", {"mixamorig:Head", "mixamorig:HeadTop_End"});
  expect_on(im, "SpineShoulder", {"mixamorig:LeftShoulder", "mixamorig:RightShoulder"});
  expect_on(im, "ShoulderLeft", {"mixamorig:LeftArm"});
  expect_on(im, "ElbowLeft", {"mixamorig:LeftForeArm"});
  expect_on(im, "WristRight", {"mixamorig:RightHand"});
  expect_on(im, "HandTipLeft", {"mixamorig:LeftHandMiddle4"});
  expect_on(im, "ThumbRight", {"mixamorig:RightHandThumb4"});
  expect_on(im, "KneeRight", {"mixamorig:RightLeg"});
  expect_on(im, "FootLeft", {"mixamorig:LeftToe_End"});
}

TEST(JointConventions, BandaiNamcoFamilyWithSixChannelsEverywhere) {
  const test::TempDir dir;
  const Rig rig = with_sides({{"hips", "Hips"},
                              {"spine", "Spine"},
                              {"chest", "Chest"},
                              {"neck", "Neck"},
                              {"head", "Head"},
                              {"head_top", "end!"}},
                             {{"clavicle", "Shoulder_*"},
                              {"upperarm", "UpperArm_*"},
                              {"forearm", "LowerArm_*"},
                              {"hand", "Hand_*"},
                              {"middle_tip", "end*!"},
                              {"thigh", "UpperLeg_*"},
                              {"shin", "LowerLeg_*"},
                              {"foot", "Foot_*"},
                              {"toe", "Toes_*"},
                              {"toe_tip", "end*!"}},
                             "L", "R");
  const Imported im = import_rig(dir, rig, /*six_channels=*/true);
  EXPECT_EQ(im.map.map.name, "hips-upperarm_l");
  // No fingers: the palm and thumb come from the forearm's line.
  expect_synthesised(im, {"HandLeft", "HandRight", "ThumbLeft", "ThumbRight"});
  expect_on(im, "SpineMid", {"Spine"});
  expect_on(im, "Head", {"Head", "Head_End"});
  expect_on(im, "ElbowLeft", {"LowerArm_L"});
  expect_on(im, "WristLeft", {"Hand_L"});
  expect_on(im, "HandTipRight", {"Hand_R_End"});
  expect_on(im, "HipLeft", {"UpperLeg_L"});
  expect_on(im, "KneeLeft", {"LowerLeg_L"});
  expect_on(im, "AnkleRight", {"Foot_R"});
  expect_on(im, "FootRight", {"Toes_R_End"});
  // HandLeft = wrist + 0.4 (wrist - elbow), beyond the wrist on the forearm's
  // line.
  const auto h = *im.kinect.skeleton.find("HandLeft"), w = *im.kinect.skeleton.find("WristLeft"),
             e = *im.kinect.skeleton.find("ElbowLeft");
  for (int k = 0; k < 3; ++k)
    EXPECT_NEAR(im.kinect.frame(1)[h * 3 + k],
                1.4 * im.kinect.frame(1)[w * 3 + k] - 0.4 * im.kinect.frame(1)[e * 3 + k], 1e-5);
}

TEST(JointConventions, BlenderDotLSuffixes) {
  const test::TempDir dir;
  const Rig rig = with_sides({{"hips", "DEF-spine"},
                              {"spine", "DEF-spine.001"},
                              {"spine2", "DEF-spine.002"},
                              {"chest", "DEF-spine.003"},
                              {"neck", "DEF-spine.004"},
                              {"head", "DEF-spine.006"}},
                             {{"clavicle", "DEF-shoulder.*"},
                              {"upperarm", "DEF-upper_arm.*"},
                              {"forearm", "DEF-forearm.*"},
                              {"hand", "DEF-hand.*"},
                              {"middle1", "DEF-f_middle.01.*"},
                              {"thigh", "DEF-thigh.*"},
                              {"shin", "DEF-shin.*"},
                              {"foot", "DEF-foot.*"},
                              {"toe", "DEF-toe.*"},
                              {"toe_tip", "end*!"}},
                             "L", "R");
  const Imported im = import_rig(dir, rig);
  EXPECT_EQ(im.map.map.name, "blender .L/_l");
  expect_synthesised(im, {"HandTipLeft", "ThumbLeft", "HandTipRight", "ThumbRight"});
  expect_on(im, "SpineBase", {"DEF-spine"});
  expect_on(im, "SpineMid", {"DEF-spine.002"});
  expect_on(im, "Neck", {"DEF-spine.004"});
  expect_on(im, "Head", {"DEF-spine.006"});
  expect_on(im, "SpineShoulder", {"DEF-shoulder.L", "DEF-shoulder.R"});
  expect_on(im, "ElbowLeft", {"DEF-forearm.L"});
  expect_on(im, "HandRight", {"DEF-f_middle.01.R"});
  expect_on(im, "KneeLeft", {"DEF-shin.L"});
  expect_on(im, "FootLeft", {"DEF-toe.L_End"});
}

TEST(JointConventions, UnrealUnderscoreLSuffixes) {
  const test::TempDir dir;
  const Rig rig = with_sides({{"hips", "pelvis"},
                              {"spine", "spine_01"},
                              {"spine2", "spine_02"},
                              {"chest", "spine_03"},
                              {"neck", "neck_01"},
                              {"head", "head"}},
                             {{"clavicle", "clavicle_*"},
                              {"upperarm", "upperarm_*"},
                              {"forearm", "lowerarm_*"},
                              {"hand", "hand_*"},
                              {"middle1", "middle_01_*"},
                              {"thigh", "thigh_*"},
                              {"shin", "calf_*"},
                              {"foot", "foot_*"},
                              {"toe", "ball_*"}},
                             "l", "r");
  const Imported im = import_rig(dir, rig);
  EXPECT_EQ(im.map.map.name, "blender .L/_l");
  expect_on(im, "SpineBase", {"pelvis"});
  expect_on(im, "SpineMid", {"spine_02"});
  expect_on(im, "SpineShoulder", {"clavicle_l", "clavicle_r"});
  expect_on(im, "ElbowRight", {"lowerarm_r"});
  expect_on(im, "KneeLeft", {"calf_l"});
  expect_on(im, "FootLeft", {"ball_l"});
}

TEST(JointConventions, KinectsOwnNames) {
  const test::TempDir dir;
  const Rig rig = with_sides(
      {{"hips", "SpineBase"}, {"spine2", "SpineMid"}, {"chest", "SpineShoulder"}, {"neck", "Neck"}, {"head", "Head"}},
      {{"upperarm", "Shoulder*"},
       {"forearm", "Elbow*"},
       {"hand", "Wrist*"},
       {"middle1", "Hand*"},
       {"middle_tip", "HandTip*"},
       {"thumb_tip", "Thumb*"},
       {"thigh", "Hip*"},
       {"shin", "Knee*"},
       {"foot", "Ankle*"},
       {"toe", "Foot*"}},
      "Left", "Right");
  const Imported im = import_rig(dir, rig);
  EXPECT_EQ(im.map.map.name, "kinect");
  expect_synthesised(im, {});
  for (const std::string& name : kinect25_skeleton().names) expect_on(im, name, {name});
}

TEST(JointConventions, Smpl) {
  const test::TempDir dir;
  const Rig rig = with_sides({{"hips", "pelvis"},
                              {"spine", "spine1"},
                              {"spine2", "spine2"},
                              {"chest", "spine3"},
                              {"neck", "neck"},
                              {"head", "head"}},
                             {{"clavicle", "*_collar"},
                              {"upperarm", "*_shoulder"},
                              {"forearm", "*_elbow"},
                              {"hand", "*_wrist"},
                              {"middle1", "*_hand"},
                              {"thigh", "*_hip"},
                              {"shin", "*_knee"},
                              {"foot", "*_ankle"},
                              {"toe", "*_foot"}},
                             "left", "right");
  const Imported im = import_rig(dir, rig);
  EXPECT_EQ(im.map.map.name, "smpl");
  expect_synthesised(im, {"HandTipLeft", "ThumbLeft", "HandTipRight", "ThumbRight"});
  expect_on(im, "SpineMid", {"spine2"});
  expect_on(im, "SpineShoulder", {"left_collar", "right_collar"});
  expect_on(im, "ShoulderLeft", {"left_shoulder"});
  expect_on(im, "ElbowLeft", {"left_elbow"});
  expect_on(im, "WristRight", {"right_wrist"});
  expect_on(im, "HandLeft", {"left_hand"});
  expect_on(im, "HipRight", {"right_hip"});
  expect_on(im, "FootLeft", {"left_foot"});
}

TEST(JointConventions, ShowMapPrintsEveryJointAndItsRule) {
  const test::TempDir dir;
  const Rig rig =
      with_sides({{"hips", "Hips"}, {"spine", "Spine"}, {"chest", "Chest"}, {"neck", "Neck"}, {"head", "Head"}},
                 {{"upperarm", "UpperArm_*"},
                  {"forearm", "LowerArm_*"},
                  {"hand", "Hand_*"},
                  {"thigh", "UpperLeg_*"},
                  {"shin", "LowerLeg_*"},
                  {"foot", "Foot_*"},
                  {"toe", "Toes_*"}},
                 "L", "R");
  BvhWriter w(rig);
  const auto file = dir.file("game.bvh", w.write());
  const test::CliResult r =
      test::run_chor(fmt::format("import {} -o {} --show-map --fps 0", file.string(), (dir.path / "corpus").string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("joint map 'hips-upperarm_l': 18 of 25 Kinect joints by name"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("ElbowLeft      <- LowerArm_L"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("(hips-upperarm_l: lowerarml)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("(synthesised: between the shoulders)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("HandTipLeft    <- "), std::string::npos) << r.output;
}

TEST(JointConventions, AMixamoPrimeContinuesWithTheShippedModel) {
  const test::TempDir dir;
  const Rig rig = with_sides({{"hips", "mixamorig:Hips"}, {"spine", "mixamorig:Spine"}, {"neck", "mixamorig:Neck"},
                              {"head", "mixamorig:Head"}},
                             {{"upperarm", "mixamorig:*Arm"}, {"forearm", "mixamorig:*ForeArm"},
                              {"hand", "mixamorig:*Hand"}, {"thigh", "mixamorig:*UpLeg"}, {"shin", "mixamorig:*Leg"},
                              {"foot", "mixamorig:*Foot"}, {"toe", "mixamorig:*ToeBase"}},
                             "Left", "Right");
  BvhWriter w(rig);
  const auto prime = dir.file("mixamo.bvh", w.write(12));
  const test::CliResult r = test::run_chor(fmt::format("generate --model {}/models/cmu-dance --prime {} --frames 10 -o {}",
                                                       CHOR_SOURCE_DIR, prime.string(), (dir.path / "out").string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(std::filesystem::exists(dir.path / "out" / "generate.json")) << r.output;
}

TEST(JointConventions, NoConventionListsWhatItCouldNotPlace) {
  const test::TempDir dir;
  const Rig rig = with_sides({{"hips", "Hips"}, {"spine", "Spine"}, {"neck", "Neck"}, {"head", "Head"}},
                             {{"upperarm", "UpperArm_*"},
                              {"forearm", "LowArm_*"},
                              {"hand", "Hand_*"},
                              {"thigh", "UpperLeg_*"},
                              {"shin", "LowerLeg_*"},
                              {"foot", "Foot_*"}},
                             "L", "R");
  BvhWriter w(rig);
  const auto file = dir.file("odd.bvh", w.write());
  const std::string message = test::expect_input_error([&] { import_clip(file, {}); }, file.string(), "skeleton");
  EXPECT_NE(message.find("'hips-upperarm_l', cannot place ElbowLeft, ElbowRight"), std::string::npos) << message;
  EXPECT_NE(message.find("ElbowLeft ~ 'LowArm_L'"), std::string::npos) << message;
  EXPECT_NE(message.find("--joint-map"), std::string::npos) << message;
}

TEST(JointConventions, TwoConventionsFittingEquallyAreAnError) {
  // Every limb joint named twice, once in each of two conventions' words.
  Skeleton s;
  auto add = [&](const std::string& name, int parent) {
    s.names.push_back(name);
    s.parents.push_back(parent);
    return static_cast<int>(s.names.size()) - 1;
  };
  const int hips = add("hips", -1), neck = add("neck", add("spine_02", add("spine", hips)));
  add("head", neck);
  for (const char* side : {"l", "r"}) {
    auto chain = [&](int parent, std::vector<std::string> names) {
      for (const std::string& n : names) parent = add(n + "_" + side, parent);
    };
    chain(neck, {"upperarm", "lowerarm", "forearm", "hand"});
    chain(hips, {"upperleg", "thigh", "lowerleg", "shin", "foot"});
  }
  const std::string message =
      test::expect_input_error([&] { kinect25_map_for(s, "twice.bvh"); }, "twice.bvh", "skeleton");
  EXPECT_NE(message.find("'hips-upperarm_l' and 'blender .L/_l' conventions equally"), std::string::npos) << message;
}

TEST(JointConventions, NamesCompareWithoutPrefixCaseOrSeparators) {
  EXPECT_EQ(normalized_joint_name("mixamorig:LeftForeArm"), "leftforearm");
  EXPECT_EQ(normalized_joint_name("Armature|upper_arm.L"), "upperarml");
  EXPECT_EQ(normalized_joint_name("UpperArm_L"), "upperarml");
  EXPECT_EQ(normalized_joint_name("DEF-thigh.R"), "thighr");
  EXPECT_EQ(normalized_joint_name("left_wrist"), "leftwrist");
}

}  // namespace
}  // namespace chor
