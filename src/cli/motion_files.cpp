#include "cli/motion_files.hpp"

#include <regex>

#include <fmt/format.h>

#include "common/errors.hpp"
#include "common/text.hpp"
#include "motion/bvh.hpp"
#include "motion/clip_store.hpp"
#include "motion/couple_clip.hpp"
#include "motion/kinect_csv.hpp"
#include "motion/retarget.hpp"

namespace chor::cli {

namespace fs = std::filesystem;
using nlohmann::json;

PrimeSpec parse_prime(const std::string& text, const std::string& flag) {
  static const std::regex range(R"((.*):(\d*)-(\d*))");
  std::smatch m;
  if (fs::exists(text) || !std::regex_match(text, m, range)) return {text, {}};
  PrimeSpec spec{m[1].str(), {}};
  try {
    if (m[2].length()) spec.range.begin = std::stoul(m[2].str());
    if (m[3].length()) spec.range.end = std::stoul(m[3].str());
  } catch (const std::out_of_range&) {
    throw ParameterError(fmt::format("{} {}: the range is out of bounds", flag, text));
  }
  if (spec.range.end && *spec.range.end <= spec.range.begin)
    throw ParameterError(fmt::format("{} {}: the range START-END needs START < END", flag, text));
  return spec;
}

void add_settings_options(CLI::App* cmd, generate::Settings& settings, const SettingsHelp& help) {
  nn::SamplingControls& sampling = settings.sampling;
  {
    const generate::Settings defaults = generate::verb_settings();
    settings.rigid = defaults.rigid;
    settings.plant_feet = defaults.plant_feet;
    settings.hold_hands = defaults.hold_hands;
    sampling = defaults.sampling;
  }
  cmd->add_option("--variations", settings.variations, help.variations)->capture_default_str();
  cmd->add_option("--seed", settings.seed, help.seed)->capture_default_str();
  cmd->add_option("--temperature", sampling.temperature, "Temperature of the mixture weights (below 1: safer choices)")
      ->capture_default_str();
  cmd->add_option("--sigma-scale", sampling.sigma_scale, "Scale of the MDN widths (0: the components' means)")
      ->capture_default_str();
  cmd->add_option("--noise-frames", sampling.noise_frames,
                  "Frames over which the random draws are correlated: a stream keeps its mixture component and moves "
                  "smoothly, each frame still drawn from the MDN (0: independent draws, the paper's)")
      ->capture_default_str();
  cmd->add_option("--blend-frames", sampling.blend_frames,
                  "With --noise-frames: frames over which a switch of mixture component is faded in, so a stream "
                  "that flickers to another component does not jump (0: the new component's mean at once)")
      ->capture_default_str();
  cmd->add_option("--component-temperature", sampling.component_temperature,
                  "Temperature of each mixture component's whole density: below 1 the confident, narrow components "
                  "gain weight and every width shrinks by its square root; above 1 the wide ones gain")
      ->capture_default_str();
  cmd->add_option_function<std::string>(
         "--sigma-schedule",
         [&sampling](const std::string& text) {
           const generate::SigmaSchedule s = generate::parse_sigma_schedule(text);
           sampling.sigma_schedule = s.keys;
           sampling.sigma_repeat = s.repeat;
         },
         "Widths that change over the generation: SECONDS:FACTOR keys on --sigma-scale, linear between them and held "
         "beyond, or looped with a last word 'repeat' (for example 0:0.8,10:1,600:1.1; '' for constant widths)")
      ->type_name("KEYS")
      ->default_str("0:0.95,15:1.1,30:0.95,repeat");
  cmd->add_flag("--most-likely", sampling.most_likely, "Take the most likely component's mean (no randomness)");
  cmd->add_flag("--rigid,!--no-rigid", settings.rigid,
                "Put every generated frame on the prime's rigid body (joint rotations solved, then forward kinematics) "
                "before the network reads it, so neither bones nor pelvis and shoulders stretch (default; --no-rigid: "
                "the network reads its raw samples, the paper's)");
  cmd->add_flag("--plant-feet,!--no-plant-feet", settings.plant_feet,
                "Keep the foot joints that stay on the floor from one frame to the next where they stood, the leg "
                "bent to them from the hip, before the network reads the frame: planted feet do not skate (default; "
                "--no-plant-feet: they slide as sampled; not for a rotations model)")
      ->capture_default_str();
  cmd->add_flag("--hold-bones", settings.hold_bones,
                "Put every generated frame back on the prime's bone lengths before the network reads it");
  cmd->add_flag("--bf16", settings.bf16,
                "bfloat16 products with float32 sums (AVX512_BF16 CPUs; about 2x faster for large models)");
  cmd->add_option("--reach", settings.reach,
                  help.partner + ": the metres over the floor from its leader beyond which a partner is drawn back, "
                  "a hundredth of the excess a frame (default: the model's, its training couples' 75th percentile "
                  "distance; 0: never)")
      ->type_name("M");
  cmd->add_flag("--hold-hands,!--no-hold-hands", settings.hold_hands,
                help.partner + ": the partner takes its leader's hands where its arms reach them, and keeps its body "
                "out of the leader's (default; --no-hold-hands: it stands and moves as sampled)");
}

std::set<std::string> parse_formats(const std::string& text, const Skeleton& skeleton, const std::string& owner) {
  std::set<std::string> formats;
  for (const std::string& f : split(text, ',')) {
    if (f != "bvh" && f != "csv" && f != "npy")
      throw ParameterError(fmt::format("--format: '{}' is not bvh, csv or npy", f));
    formats.insert(f);
  }
  if (formats.count("bvh") && is_couple(skeleton))
    throw ParameterError(fmt::format("--format bvh: a BVH file holds one dancer's body; {} dances two: give --format "
                                     "npy (a chor clip of both, which chor render draws)", owner));
  if (formats.count("csv") && !skeleton.same_joints(kinect25_skeleton()))
    throw ParameterError(fmt::format("--format csv: Kinect v2 CSV needs a kinect25 model; {} is on a {}-joint skeleton",
                                     owner, skeleton.size()));
  return formats;
}

json write_outputs(const std::vector<Clip>& clips, const std::set<std::string>& formats, const fs::path& dir) {
  fs::create_directories(dir);
  json written = json::array();
  for (const Clip& clip : clips) {
    json files = json::array();
    if (formats.count("bvh")) {
      write_bvh(clip, dir / (clip.name + ".bvh"));
      files.push_back(clip.name + ".bvh");
    }
    if (formats.count("csv")) {
      write_kinect_csv(clip, dir / (clip.name + ".csv"));
      files.push_back(clip.name + ".csv");
    }
    if (formats.count("npy")) {
      save_clip(clip, dir);
      files.push_back(clip.name + ".json");
      files.push_back(clip.name + ".npy");
    }
    written.push_back({{"name", clip.name}, {"files", files}});
  }
  return written;
}

}  // namespace chor::cli
