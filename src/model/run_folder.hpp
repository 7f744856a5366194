// Reading a run folder's weights, for every verb that loads a model (the
// layout is docs/ARCHITECTURE.md's "Run"; chor train writes it,
// train/run_folder.hpp):
//   config.json                 model and training settings, corpus skeleton, rate and normalization
//   checkpoints/latest/         model.safetensors (and the optimizer's state, for a resumed run)
//   checkpoints/best/           model.safetensors (the lowest validation NLL so far)
#pragma once
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/safetensors.hpp"
#include "nn/model.hpp"

namespace chor::model {

// The run folder's config.json and a checkpoint's parameters, for the verbs that load a model.
struct LoadedModel {
  nn::ModelLayout layout;
  std::vector<float> params;
  nlohmann::json config;  // config.json as written
  long step = 0;
  // The checkpoint read: `which`, or "latest" where "best" fell back to it.
  // Manifests record this one, so that they name the weights that danced.
  std::string checkpoint;
};
// `which` is "best" or "latest". A run without checkpoints/best (stopped
// before its first validation and its end, which write one) gives its latest
// weights for "best", and says so on stderr.
LoadedModel load_model(const std::filesystem::path& run, const std::string& which = "best");

// A model.safetensors's parameters in `layout`; InputError naming `file` for a
// missing or misshapen tensor or a value that is not finite.
std::vector<float> params_from_file(const nn::ModelLayout& layout, const SafeTensorsFile& f, const std::string& file);

// A count in a safetensors file's metadata (its "step"); InputError naming `file` and `field` unless whole.
std::uint64_t parse_count(const std::string& text, const std::string& file, const char* field);

}  // namespace chor::model
