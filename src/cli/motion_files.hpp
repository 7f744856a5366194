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
#include "motion/clip.hpp"

namespace chor::cli {

struct PrimeSpec {
  std::filesystem::path file;
  generate::FrameRange range;
};

// "FILE", "FILE:START-END" or "FILE:START-" (frames of the file, END
// exclusive); `flag` names the option in errors.
PrimeSpec parse_prime(const std::string& text, const std::string& flag = "--prime");

// --temperature, --sigma-scale, --noise-frames, --most-likely, --rigid /
// --no-rigid and --hold-bones, set first to the verbs' defaults
// (generate::kDefaultRigid, generate::verb_sampling()).
void add_sampling_options(CLI::App* cmd, nn::SamplingControls& sampling, bool& rigid, bool& hold_bones, bool& plant_feet);

// "bvh,csv,npy" -> the set; csv needs a kinect25 skeleton (`owner` names
// what is on `skeleton` in the error).
std::set<std::string> parse_formats(const std::string& text, const Skeleton& skeleton, const std::string& owner);

// Every clip in each format into `dir` (made if needed); returns
// [{"name", "files"}] for a manifest, which the caller writes last.
nlohmann::json write_outputs(const std::vector<Clip>& clips, const std::set<std::string>& formats,
                             const std::filesystem::path& dir);

}  // namespace chor::cli
