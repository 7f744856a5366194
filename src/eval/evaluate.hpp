// chor eval: "is it dance, is it theirs, is it new?" A trained run on a
// corpus's held-out clips: its validation NLL, then a generated stretch from
// each of a few held-out primes, measured (metrics.hpp) beside the same
// figures for the MSE-LSTM baseline, constant-velocity extrapolation (the
// paper's eq. 7) and the real held-out dance; and the distribution measures
// of the dance papers (distribution.hpp: FID_k, FID_g, Div_k, Div_g, PFC).
#pragma once
#include <cstdint>
#include <filesystem>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "eval/classifier.hpp"
#include "eval/distribution.hpp"
#include "eval/grounding.hpp"
#include "eval/metrics.hpp"
#include "eval/quality.hpp"
#include "generate/settings.hpp"
#include "motion/clip.hpp"
#include "nn/model.hpp"

namespace chor::eval {

struct Settings {
  int primes = 3;            // phrases from the validation clips
  double prime_seconds = 3;  // each prime's length
  double seconds = 60;       // generated after each prime
  std::string checkpoint = "best";
  // How the networks (model, MSE baseline) generate, as chor generate does:
  // continuations of each prime (variations), the seed of the sampling (prime
  // i draws with seed + i; the primes do not depend on it), the sampling and
  // frame settings. Its frames are `seconds` at the model's rate (the
  // report's settings hold them); include_prime is not read.
  generate::Settings generation{.variations = 3};
  void validate() const;  // ParameterError naming the option
};

// Real dance's mean joint speed times this: a window below it is frozen.
constexpr double kFreezeFraction = 0.05;

struct Inputs {
  std::filesystem::path model, corpus;
  std::optional<std::filesystem::path> baseline;  // a run trained with --loss mse
  // The paper's plain setup: an MDN run trained in world coordinates, sampled
  // as the paper samples (unbiased: none of Settings' sampling controls,
  // --rigid or --hold-bones apply to it).
  std::optional<std::filesystem::path> paper = std::nullopt;
};

// A prime: frames [begin, end) of a validation clip.
struct Prime {
  std::string clip;
  std::size_t index = 0;  // of the clip in the corpus
  std::size_t begin = 0, end = 0;
};

// A network on the corpus's validation windows (those chor train validates on).
struct Validation {
  double nll_per_frame = std::numeric_limits<double>::quiet_NaN();  // MDN only
  double nll_per_dim = std::numeric_limits<double>::quiet_NaN();
  double mse = std::numeric_limits<double>::quiet_NaN();  // per value, in the model's normalized units
  std::size_t windows = 0;
  int window_frames = 0;
};

struct MotionFigures {
  std::size_t clips = 0;
  double seconds = 0;  // of motion measured, all clips together
  BoneDeviation bones;
  DistanceDeviation stretch;  // over the reference's rigid pairs
  Energy energy;
  double jerk_mps3 = 0;
  FootSkating feet;
  Grounding grounding;  // on the clip's own floor, root height, knee bend (grounding.hpp)
  // The classifier two-sample test (classifier.hpp) against the real held-out
  // dance; for real held-out dance itself, the corpus's training clips against
  // it (other real takes: the level to reach). nullopt: too few windows.
  std::optional<TwoSampleTest> classifier;
  std::optional<Diversity> diversity;
  std::optional<Novelty> novelty;
  std::optional<Distribution> distribution;  // absent where the skeleton has no SMPL map, or no window fits
  std::vector<MinuteFigures> minutes;        // per minute (quality.hpp); empty for real dance
};

// The quality figures (quality.hpp) of all of a method's frames, from what measure() found.
QualityFigures quality_summary(const MotionFigures& motion);

struct Method {
  std::string key;    // "model", "mse_baseline", "paper", "constant_velocity", "real"
  std::string label;  // for people
  std::string run;    // the run folder of a trained method
  std::optional<Validation> validation;
  MotionFigures motion;
};

// What the generated dance is held to, all from the training frames.
struct Reference {
  std::vector<std::string> bones;  // "Parent-Child"
  std::vector<double> bone_lengths_m;
  std::vector<std::string> rigid;  // "A-B", the rigid pairs (bones among them)
  RigidPairs rigid_pairs;
  std::vector<std::string> foot_joints;
  FootContact feet;
  double energy_mps = 0;  // real dance's mean joint speed
  double freeze_below_mps = 0;
  std::size_t novelty_windows = 0;  // training windows searched
  NoveltyOptions novelty;
  std::optional<DistributionReference> distribution;  // absent where the skeleton has no SMPL map
  ClassifierOptions classifier;                        // how the two-sample tests ran
};

struct Report {
  std::string model_run, checkpoint, corpus;
  std::string date;  // YYYY-MM-DD, local time, when the report was made
  long step = 0;
  double fps = 30;
  Settings settings;
  std::vector<Prime> primes;
  Reference reference;
  std::vector<Method> methods;  // model, [mse_baseline,] [paper,] constant_velocity, real
  std::vector<TargetCheck> targets;  // the model's, against real held-out dance (quality.hpp)
  std::vector<std::string> notes;
  const Method* find(const std::string& key) const;
};

// Throws ParameterError for bad settings and InputError naming the file and
// field for a run or corpus that cannot be read or do not fit each other.
// `progress` hears one line per stage.
Report evaluate(const Inputs& inputs, const Settings& settings,
                const std::function<void(const std::string&)>& progress = {});

// The paper's eq. (7) run generatively: x_t = 2 x_{t-1} - x_{t-2}, from the
// prime's last two frames, `frames` frames on.
Clip constant_velocity_continuation(const Clip& prime, std::size_t frames);

nlohmann::json to_json(const Report& report);

}  // namespace chor::eval
