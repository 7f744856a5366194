// How a generation samples and settles its frames: one struct that chor
// generate, session, eval (and eval --duet) and the studio fill, that the
// generator reads, and that generate.json, session.json's generations and
// chor eval's reports hold in one JSON form (to_json / settings_from_json).
#pragma once
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "nn/sampling.hpp"

namespace chor::generate {

// What the verbs sample with unless told otherwise (chor generate, session,
// eval and the studio; the library's Settings default to the paper's plain
// unbiased sampling): every frame put on the prime's rigid body, and draws
// correlated over 12 frames (0.4 s). On the shipped model this brought jerk
// from 12x real dance's to under 2x and foot skating from 3x to below real
// dance's (README, Quality).
constexpr bool kDefaultRigid = true;
// Nor slide their planted feet (Settings::plant_feet): the verbs plant them unless told --no-plant-feet.
constexpr bool kDefaultPlantFeet = true;
// And partners hold their leaders' hands (Settings::hold_hands): --no-hold-hands lets them go.
constexpr bool kDefaultHoldHands = true;
constexpr double kDefaultNoiseFrames = 12;
// Frames over which the verbs fade in a switch of mixture component (nn::ComponentBlend): a
// flicker between components moved the root 4-9 cm in one frame; faded over 8 frames, the
// shipped model's jerk fell from 1.5x real dance's to 0.6x (issue 30).
constexpr double kDefaultBlendFrames = 8;

// Widths over time: "SECONDS:FACTOR,...[,repeat]" (for example
// "0:0.8,10:1,600:1.1"; "repeat" last loops it). ParameterError naming `name`
// (the flag or field) for bad text or keys out of order; "" is constant.
// check_sigma_schedule checks keys read elsewhere.
struct SigmaSchedule {
  std::vector<nn::SigmaKey> keys;
  bool repeat = false;
};
constexpr std::size_t kMaxSigmaKeys = 10000;
SigmaSchedule parse_sigma_schedule(const std::string& text, const std::string& name = "--sigma-schedule");
void check_sigma_schedule(const std::vector<nn::SigmaKey>& schedule, const std::string& name);
// The verbs' widths breathe: 0.95 of the MDN's, rising to 1.1 over 15 s and
// back, every 30 s. Wide phases keep the dance from the training windows
// (novelty), narrow ones let the feet settle (skating): on the shipped model
// it was the one setting that met every target in every minute (README, Quality).
SigmaSchedule default_sigma_schedule();
// What the verbs sample with unless told otherwise: correlated noise and the breathing widths.
nn::SamplingControls verb_sampling();

struct Settings {
  long frames = 300;
  int variations = 1;
  std::uint64_t seed = 1;
  nn::SamplingControls sampling{};  // (1, 1, off): the paper's unbiased sampling
  bool include_prime = false;     // start each clip with the prime
  bool bf16 = false;              // bfloat16 products (float32 sums), where the CPU has AVX512_BF16
  bool hold_bones = false;        // put every generated frame back on the prime's bone lengths before feeding it back
  bool rigid = false;             // put every generated frame on the prime's rigid body (rotations solved, then
                                  // forward kinematics) before feeding it back: bones and girdles cannot stretch.
                                  // Both are no-ops for a rotations model, whose frames are on that body already.
  bool plant_feet = false;        // move every generated frame over the floor so that feet on the floor do not
                                  // slide (motion/foot_plant.hpp) before feeding it back; not for a rotations model
  // A partner straying farther from its leader over the floor is drawn back
  // (model::pull_within_reach), metres; none: the model's reach_m; 0: never.
  std::optional<double> reach{};
  // A partner holds its leader's hands where its arms reach them and keeps
  // its body out of the leader's (generate/partner_contact.hpp).
  bool hold_hands = false;
  void validate() const;          // ParameterError naming the option
};

// What the verbs start from before their options: the Settings above with
// the verbs' defaults (kDefaultRigid, kDefaultPlantFeet, kDefaultHoldHands,
// verb_sampling()). chor generate, session, eval and chor's Python module.
Settings verb_settings();

// One setting by its option's name, the verbs' flag without its dashes and
// with underscores (temperature, sigma_scale, noise_frames, ..., rigid,
// plant_feet, reach): what chor's Python keyword arguments set, so that they
// have chor generate's names. `value` is a number, a bool (the flags), a
// string (sigma_schedule, as the flag's text) or null (reach: the model's).
// ParameterError naming `name` for an unknown setting or a value of the wrong
// type; the values themselves are checked by validate().
void set_option(Settings& settings, const std::string& name, const nlohmann::json& value);
// The names set_option knows, in the flags' order.
std::vector<std::string> option_names();

// ParameterError naming --reach unless it is none or 0-100 m.
void check_reach(const std::optional<double>& reach);

// The one JSON form of Settings, merged into the object of the file that
// holds it (generate.json, a session.json generation, an eval report's
// "settings"): frames, variations, seed, sampling {temperature, sigma_scale,
// most_likely, noise_frames, component_temperature, sigma_schedule
// [[seconds, factor], ...], sigma_repeat}, include_prime, bf16, hold_bones,
// rigid, plant_feet, reach_m (null: the model's), hold_hands.
nlohmann::json to_json(const Settings& settings);
nlohmann::json sampling_to_json(const nn::SamplingControls& sampling);
nlohmann::json sigma_schedule_to_json(const std::vector<nn::SigmaKey>& schedule);  // [[seconds, factor], ...]

// Reads it back from `j`: InputError naming `file` and the field by its path
// (`path`.sampling.temperature) for one missing or of the wrong type, and
// naming `path` for settings validate() refuses. frames, variations, seed and
// sampling's temperature, sigma_scale and most_likely must be there; the
// rest read as files written before them sampled (independent draws,
// constant widths, no settling, the model's reach).
Settings settings_from_json(const nlohmann::json& j, const std::string& file, const std::string& path);

}  // namespace chor::generate
