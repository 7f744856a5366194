// A run folder, as chor train writes it (every verb that loads a model
// reads it with model/run_folder.hpp's load_model) (docs/ARCHITECTURE.md, "Run"):
//   config.json                 model and training settings, corpus skeleton, rate and normalization
//   checkpoints/latest/         model.safetensors, optimizer.safetensors, state.json (step, RNG, best;
//                               with truncated BPTT the lanes' positions, and recurrent.safetensors their state)
//   checkpoints/best/           model.safetensors, state.json (the lowest validation NLL so far)
//   metrics.json                the final model beside the baselines (validation.hpp)
//   log.jsonl                   one JSON object per logged step
// Every file is written atomically: a folder holds a whole checkpoint or none.
#pragma once
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/safetensors.hpp"
#include "model/run_folder.hpp"
#include "motion/corpus.hpp"
#include "nn/model.hpp"
#include "train/optimizer.hpp"
#include "train/train_config.hpp"
#include "train/windows.hpp"

namespace chor::train {

// ---------------------------------------------------------------- config.json

// config.json's content: `corpus` (the frames trained on, augmented or not) gives
// the skeleton and rate, `recorded` (as imported) the joints its dance keeps straight.
nlohmann::json run_config(const Corpus& corpus, const Corpus& recorded, const Normalization& normalization,
                          const std::string& corpus_path, const TrainConfig& config);

// ---------------------------------------------------------------- checkpoints

// checkpoints/latest/state.json: where a resumed run goes on from.
struct RunState {
  long step = 0;
  std::string rng;
  std::vector<WindowRef> lanes;  // truncated BPTT
  double best_val = std::numeric_limits<double>::infinity();
  long best_step = 0;
};
nlohmann::json to_json(const RunState& s);
RunState run_state_from_json(const nlohmann::json& j, const std::string& file);

// The moments of optimizer.safetensors, `n` values each.
OptimizerState load_optimizer(const std::filesystem::path& file, std::size_t n);
// recurrent.safetensors: `layers` h and c of `size` values each; empty when the file is absent (no --tbptt).
nn::RecurrentState<float> recurrent_from_file(const std::filesystem::path& file, int layers, std::size_t size);

// `carried` empty: no recurrent.safetensors.
void save_latest(const std::filesystem::path& run, const nn::ModelLayout& layout, const std::vector<float>& params,
                 const OptimizerState& opt, const RunState& state, const nn::RecurrentState<float>& carried);
void save_best(const std::filesystem::path& run, const nn::ModelLayout& layout, const std::vector<float>& params,
               long step, double val);

// ---------------------------------------------------------------- log.jsonl

// Keeps the log lines up to `step`: after a resume the log continues exactly from the checkpoint.
void truncate_log(const std::filesystem::path& log, long step);

}  // namespace chor::train
