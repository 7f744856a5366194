// What a run starts from: fresh weights (or config.init's best, fine-tuning),
// or its latest checkpoint to resume. In a data-parallel job rank 0 alone
// reads it, as it alone holds the run folder, and sends it to the others;
// each rank then keeps its own lanes of the recurrent state.
#pragma once
#include <filesystem>
#include <functional>
#include <vector>

#include <nlohmann/json.hpp>

#include "motion/corpus.hpp"
#include "nn/model.hpp"
#include "train/collective.hpp"
#include "train/optimizer.hpp"
#include "train/run_folder.hpp"
#include "train/train_config.hpp"
#include "train/windows.hpp"

namespace chor::train {

// What a run starts from: fresh weights, or its latest checkpoint. Rank 0
// reads it (only it needs the run folder) and sends it to the others.
struct StartingPoint {
  std::vector<float> params;
  OptimizerState opt;
  RunState state;
  nn::RecurrentState<float> carried;  // truncated BPTT: every lane of the global batch
};

// A solo model's weights in a partner model's layout (chor train --partner
// --init SOLO_RUN; the models alike but for the condition): every tensor is
// the solo model's, and layer 0 reads the leader through columns that start
// at zero, so the partner first dances as the solo model does and learns to listen.
std::vector<float> partner_from_solo(const nn::ModelLayout& partner, const nn::ModelLayout& solo,
                                     const std::vector<float>& solo_params);

// A partner run started from another run (--init RUN: a solo run, or a
// partner run, perhaps itself started from a solo one) reads its own values
// normalized as that run's model learned them, and its leader's as its
// training rows give: this sets `normalization`'s first config.model.input
// values to that run's (on resume, to those the run's config.json adopted).
// A solo run keeps its own. Rank 0 reads, every rank gets them.
void init_normalization(Collective& comm, const TrainConfig& config, const std::filesystem::path& run, bool resume,
                        Normalization& normalization);

// Where the run starts, on every rank: rank 0 reads it (a fresh run creates
// run/checkpoints; a resumed one reads checkpoints/latest and cuts its log
// back to that step) and writes run/config.json with `config_json`'s content,
// then sends it to the others.
StartingPoint start_run(Collective& comm, const nn::ModelLayout& layout, const TrainConfig& config,
                        const Normalization& normalization, const std::filesystem::path& run, bool resume,
                        const std::function<nlohmann::json()>& config_json);

// The shard's lanes of a recurrent state over the global batch ([B, H] a layer).
nn::RecurrentState<float> lanes_of(const nn::RecurrentState<float>& all, Shard shard, int hidden);

}  // namespace chor::train
