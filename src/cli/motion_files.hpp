// What chor generate, session and eval share on the command line: a phrase
// given as FILE[:START-END], how the model samples, and the motion formats
// clips are written in.
#pragma once
#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "generate/generate.hpp"
#include "generate/settings.hpp"
#include "motion/clip.hpp"

namespace chor::cli {

struct PrimeSpec {
  std::filesystem::path file;
  generate::FrameRange range;
};

// "FILE", "FILE:START-END" or "FILE:START-" (frames of the file, END
// exclusive); `flag` names the option in errors.
PrimeSpec parse_prime(const std::string& text, const std::string& flag = "--prime");

// The flags of generate::Settings that every generating verb takes (chor
// generate, session continue, eval and eval --duet), its fields set first to
// the verbs' defaults (generate::kDefaultRigid, kDefaultPlantFeet,
// verb_sampling()): --variations, --seed, --temperature, --sigma-scale,
// --noise-frames, --component-temperature, --sigma-schedule, --most-likely,
// --rigid / --no-rigid, --plant-feet / --no-plant-feet, --hold-bones, --bf16
// and --reach. --frames and --include-prime are the verbs' own (eval
// generates --seconds and measures what follows the prime).
struct SettingsHelp {
  std::string variations;  // what --variations counts
  std::string seed;        // what --seed seeds
  std::string partner;     // when --reach applies ("With a partner model")
};
void add_settings_options(CLI::App* cmd, generate::Settings& settings, const SettingsHelp& help);

// "bvh,csv,npy" -> the set; csv needs a kinect25 skeleton (`owner` names
// what is on `skeleton` in the error).
std::set<std::string> parse_formats(const std::string& text, const Skeleton& skeleton, const std::string& owner);

// Every clip in each format into `dir` (made if needed); returns
// [{"name", "files"}] for a manifest, which the caller writes last.
nlohmann::json write_outputs(const std::vector<Clip>& clips, const std::set<std::string>& formats,
                             const std::filesystem::path& dir);

}  // namespace chor::cli
