#include "train/starting_point.hpp"

#include <cmath>
#include <string>
#include <tuple>

#include <fmt/format.h>

#include "common/atomic_file.hpp"
#include "common/errors.hpp"
#include "motion/clip_store.hpp"

namespace chor::train {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// A partner model started from a solo dancer (chor train --partner --init
// SOLO_RUN): the models match but for the partner's condition.
bool solo_to_partner(const nn::ModelConfig& ours, const json& theirs) {
  return ours.condition > 0 && theirs.value("condition", 0) == 0;
}

// A vocabulary fine-tunes a vocabulary of its shape only, and a chor-rnn model a chor-rnn model.
void check_vocabulary_shape(const TrainConfig& config, const json& from_train) {
  const json theirs = from_train.value("vocabulary", json());
  if (theirs.is_null() != !config.vocabulary)
    throw ParameterError(fmt::format("--init {}: {} a vocabulary run (chor train --vocabulary), this run {}", config.init,
                                     theirs.is_null() ? "is not" : "is", config.vocabulary ? "is" : "is not"));
  if (!config.vocabulary) return;
  const json ours = model::to_json(*config.vocabulary);
  for (const char* key : {"latent", "encoder_hidden", "phrase_frames", "bidirectional"})
    if (theirs.value(key, json()) != ours.at(key))
      throw ParameterError(fmt::format("--init {}: its vocabulary's {} is {}, this run's {}", config.init, key,
                                       theirs.value(key, json()).dump(), ours.at(key).dump()));
}

// The weights a fresh run starts from: config.init's best, or new ones.
std::vector<float> initial_parameters(const nn::ModelLayout& layout, const TrainConfig& config,
                                      const Normalization& normalization) {
  std::vector<float> params;
  if (config.init.empty() && config.vocabulary) {  // the encoder and posterior at their own widths' scale
    nn::init_vae_parameters(nn::make_vae_layout(model::vae_config(config.model, *config.vocabulary)), config.seed, params);
    return params;
  }
  if (config.init.empty()) {
    nn::init_parameters(layout, config.seed, params);
    return params;
  }
  const model::LoadedModel from = model::load_model(config.init, "best");
  const std::string coords = from.config.at("train").value("coordinates", "world");
  if (coords != to_string(config.coords))
    throw ParameterError(fmt::format("--init {}: it reads {} coordinates, this run {}", config.init, coords,
                                     to_string(config.coords)));
  const json& partner = from.config.at("train").value("partner", json::object());
  const json this_run = to_json(config);
  const json ours_partner = this_run.value("partner", json::object());
  for (const auto& [key, plain, option] : {std::tuple{"follower_root", "integrated", "--follower-root"},
                                           std::tuple{"follower_velocity", "own", "--follower-velocity"}}) {
    const std::string theirs = partner.value(key, plain), ours = ours_partner.value(key, plain);
    if (theirs != ours)
      throw ParameterError(
          fmt::format("--init {}: its {} is {}, this run's {} ({})", config.init, key, theirs, ours, option));
  }
  check_vocabulary_shape(config, from.config.at("train"));
  json ours = this_run.at("model");
  const json& theirs = from.config.at("train").at("model");
  const bool solo = solo_to_partner(config.model, theirs);
  if (solo) ours.erase("condition");
  if (ours != theirs)
    throw ParameterError(fmt::format("--init {}: its model {} is not this run's {}", config.init, theirs.dump(), ours.dump()));
  // A solo model's normalization is the partner's for its own values (init_normalization).
  const json& norm = from.config.at("normalization");
  for (std::size_t i = 0; i < norm.at("mean").size(); ++i)
    if (std::abs(norm.at("mean").at(i).get<double>() - normalization.mean[i]) > 1e-6 ||
        std::abs(norm.at("std").at(i).get<double>() - normalization.std[i]) > 1e-6)
      throw ParameterError(fmt::format("--init {}: it was trained with another normalization (value {}): "
                                       "fine-tune on the corpus it was trained on",
                                       config.init, i));
  return solo ? partner_from_solo(layout, from.layout, from.params) : from.params;
}

StartingPoint read_starting_point(const nn::ModelLayout& layout, const TrainConfig& config,
                                  const Normalization& normalization, const fs::path& run, bool resume) {
  StartingPoint p;
  const fs::path latest = run / "checkpoints" / "latest";
  if (!resume) {
    fs::create_directories(run / "checkpoints");
    p.params = initial_parameters(layout, config, normalization);
    return p;
  }
  if (!fs::exists(latest / "state.json"))
    throw InputError(run.string(), 0, "", "has no checkpoint to resume from (checkpoints/latest/state.json)");
  p.state = run_state_from_json(read_json_file(latest / "state.json"), (latest / "state.json").string());
  p.params = model::params_from_file(layout, load_safetensors(latest / "model.safetensors"),
                              (latest / "model.safetensors").string());
  p.opt = load_optimizer(latest / "optimizer.safetensors", p.params.size());
  p.carried = recurrent_from_file(latest / "recurrent.safetensors", config.model.layers,
                                  static_cast<std::size_t>(config.batch) * config.model.hidden);
  truncate_log(run / "log.jsonl", p.state.step);
  return p;
}

void broadcast_starting_point(Collective& comm, StartingPoint& p) {
  if (comm.size() == 1) return;
  broadcast_floats(comm, p.params);
  std::string state = comm.rank() == 0 ? to_json(p.state).dump() : std::string();
  broadcast_string(comm, state);
  if (comm.rank() != 0) p.state = run_state_from_json(json::parse(state), "rank 0's checkpoint state");
  broadcast_floats(comm, p.opt.first);
  broadcast_floats(comm, p.opt.second);
  p.opt.step = static_cast<long>(broadcast_count(comm, static_cast<std::uint64_t>(p.opt.step)));
  const std::size_t layers = broadcast_count(comm, p.carried.h.size());
  p.carried.h.resize(layers);
  p.carried.c.resize(layers);
  for (std::size_t l = 0; l < layers; ++l) {
    broadcast_floats(comm, p.carried.h[l]);
    broadcast_floats(comm, p.carried.c[l]);
  }
}

}  // namespace

std::vector<float> partner_from_solo(const nn::ModelLayout& ours, const nn::ModelLayout& solo,
                                     const std::vector<float>& solo_params) {
  std::vector<float> params(ours.parameters, 0.f);
  for (const nn::TensorInfo& t : ours.tensors) {
    const nn::TensorInfo* from = solo.find(t.name);
    if (!from) throw std::logic_error("partner_from_solo: the solo model has no " + t.name);
    const std::size_t rows = t.shape[0], cols = t.size / rows, from_cols = from->size / rows;
    for (std::size_t r = 0; r < rows; ++r)
      std::copy_n(solo_params.begin() + static_cast<std::ptrdiff_t>(from->offset + r * from_cols), from_cols,
                  params.begin() + static_cast<std::ptrdiff_t>(t.offset + r * cols));
  }
  return params;
}

void init_normalization(Collective& comm, const TrainConfig& config, const fs::path& run, bool resume,
                        Normalization& normalization) {
  if (!config.partner || config.init.empty()) return;
  std::vector<float> own;
  on_every_rank(comm, [&] {
    if (comm.rank() != 0) return;
    // The solo run's values, or those a partner run started from one adopted
    // (so a fine-tuned partner fine-tunes again); a resumed run reads what it
    // adopted, even if the run it started from has gone since.
    const fs::path adopted = resume ? run / "config.json" : fs::path(config.init) / "config.json";
    const json norm = read_json_file(adopted).at("normalization");
    const std::size_t c = static_cast<std::size_t>(config.model.input);
    if (norm.at("mean").size() < c || norm.at("std").size() < c)
      throw InputError(adopted.string(), 0, "normalization", fmt::format("has fewer than the model's {} values", c));
    for (std::size_t i = 0; i < c; ++i) own.push_back(norm.at("mean").at(i).get<float>());
    for (std::size_t i = 0; i < c; ++i) own.push_back(norm.at("std").at(i).get<float>());
  });
  broadcast_floats(comm, own);
  for (std::size_t i = 0; i < own.size() / 2; ++i) {
    normalization.mean[i] = own[i];
    normalization.std[i] = own[own.size() / 2 + i];
  }
}

StartingPoint start_run(Collective& comm, const nn::ModelLayout& layout, const TrainConfig& config,
                        const Normalization& normalization, const fs::path& run, bool resume,
                        const std::function<json()>& config_json) {
  StartingPoint start;
  on_every_rank(comm, [&] {
    if (comm.rank() != 0) return;
    start = read_starting_point(layout, config, normalization, run, resume);
    // config.json says how to rebuild the model; rewritten on resume for the new step count.
    write_file_atomic(run / "config.json", config_json().dump(1) + "\n");
  });
  broadcast_starting_point(comm, start);
  return start;
}

nn::RecurrentState<float> lanes_of(const nn::RecurrentState<float>& all, Shard shard, int hidden) {
  nn::RecurrentState<float> mine;
  const auto from = static_cast<std::ptrdiff_t>(shard.first) * hidden, n = static_cast<std::ptrdiff_t>(shard.count) * hidden;
  for (std::size_t l = 0; l < all.h.size(); ++l) {
    mine.h.emplace_back(all.h[l].begin() + from, all.h[l].begin() + from + n);
    mine.c.emplace_back(all.c[l].begin() + from, all.c[l].begin() + from + n);
  }
  return mine;
}

}  // namespace chor::train
