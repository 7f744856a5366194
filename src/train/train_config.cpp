#include "train/train_config.hpp"

#include <fmt/format.h>

#include "common/errors.hpp"
#include "common/json_field.hpp"
#include "model/run_config.hpp"

namespace chor::train {

using nlohmann::json;

void TrainConfig::validate() const {
  model.validate();
  optimizer.validate();
  auto need = [](bool ok, const char* field, const std::string& what) {
    if (!ok) throw ParameterError(fmt::format("{}: {}", field, what));
  };
  need(seq >= 1 && seq <= 100000, "--seq", "must be between 1 and 100000 frames");
  need(batch >= 1 && batch <= 100000, "--batch", "must be between 1 and 100000 windows");
  need(steps >= 1, "--steps", "must be at least 1");
  need(val_every >= 1, "--val-every", "must be at least 1");
  need(checkpoint_every >= 1, "--checkpoint-every", "must be at least 1");
  need(log_every >= 1, "--log-every", "must be at least 1");
  need(val_windows >= 1, "--val-windows", "must be at least 1");
  need(input_noise >= 0 && input_noise <= 10, "--input-noise", "must be between 0 and 10 (normalized units)");
  need(auto_condition >= 0 && auto_condition <= 1000, "--auto-condition", "must be between 0 and 1000 frames");
  need(!(auto_condition > 0 && tbptt), "--auto-condition", "does not combine with --tbptt");
  need(dropout >= 0 && dropout < 1, "--dropout", "must be a probability at least 0 and below 1");
  need(dropout == 0 || model.layers > 1, "--dropout", "acts between LSTM layers: needs --layers 2 or more");
  augment.validate();
  if (vocabulary) validate_vocabulary();
  if (!partner) return;
  need(partner->leader == 0 || partner->leader == 1, "--leader", "must be a or b (the couple's first or second dancer)");
  need(!partner->velocity_from_leader || root_relative(coords), "--follower-velocity",
       "leader needs --coords root-relative or grounded (the root's slot holds its velocity)");
  need(!partner->root_from_leader || root_relative(coords), "--follower-root",
       "leader needs --coords root-relative or grounded (the root's slot holds its floor offset from the leader)");
}

// What a vocabulary's VAE trains with and without (each refusal names the flag).
void TrainConfig::validate_vocabulary() const {
  auto need = [](bool ok, const char* field, const std::string& what) {
    if (!ok) throw ParameterError(fmt::format("{}: {}", field, what));
  };
  const model::VocabularyShape& v = *vocabulary;
  nn::make_vae_layout(model::vae_config(model, v));  // the VAE's own checks
  need(!partner, "--vocabulary", "a vocabulary is of one dancer: not with --partner");
  need(model.head == nn::HeadKind::Mdn, "--vocabulary", "its decoder is an MDN: not with --loss mse");
  need(seq % v.phrase_frames == 0, "--seq",
       fmt::format("{} frames is not a whole number of {}-frame phrases", seq, v.phrase_frames));
  need(!tbptt, "--tbptt", "does not combine with --vocabulary (each window's phrases are encoded whole)");
  need(dropout == 0, "--dropout", "does not combine with --vocabulary");
  need(!bf16, "--bf16", "does not combine with --vocabulary yet (its encoder's passes are float32)");
  need(v.beta >= 0 && v.beta <= 100, "--beta", "must be between 0 and 100");
  need(v.free_bits >= 0 && v.free_bits <= 100, "--free-bits", "must be between 0 and 100 nats");
  need(v.kl_anneal_steps >= 0, "--kl-anneal", "must be 0 or more steps");
  need(v.symbols >= 1 && v.symbols <= 100000, "--symbols", "must be between 1 and 100000");
}

// Every setting but the augmentation's.
static json settings_json(const TrainConfig& c) {
  const nn::ModelConfig& m = c.model;
  const OptimizerConfig& o = c.optimizer;
  return {{"model", model::to_json(m)},
          {"optimizer",
           {{"kind", to_string(o.kind)}, {"lr", o.lr}, {"rms_decay", o.rms_decay}, {"beta1", o.beta1},
            {"beta2", o.beta2}, {"eps", o.eps}, {"weight_decay", o.weight_decay}, {"clip_norm", o.clip_norm}}},
          {"seq", c.seq}, {"batch", c.batch}, {"steps", c.steps}, {"val_every", c.val_every},
          {"checkpoint_every", c.checkpoint_every}, {"log_every", c.log_every}, {"val_windows", c.val_windows},
          {"seed", c.seed}, {"tbptt", c.tbptt}, {"input_noise", c.input_noise}, {"auto_condition", c.auto_condition},
          {"dropout", c.dropout}, {"init", c.init.empty() ? json(nullptr) : json(c.init)},
          {"coordinates", to_string(c.coords)}};
}

json to_json(const TrainConfig& c) {
  json out = settings_json(c);
  // Only an augmented run says so: other runs' config.json stay as they were.
  if (c.augment.any()) out["augment"] = augment_to_json(c.augment);
  // Only a partner run says so, likewise.
  if (c.partner) out["partner"] = model::to_json(*c.partner);
  if (c.vocabulary) out["vocabulary"] = model::to_json(*c.vocabulary);
  if (c.bf16) out["bf16"] = true;  // likewise
  return out;
}

TrainConfig train_config_from_json(const json& j, const std::string& file) {
  TrainConfig c;
  c.model = model::model_config_from_json(j, file);
  const json o = json_field<json>(j, "optimizer", file);
  c.optimizer.kind = parse_optimizer(json_field<std::string>(o, "kind", file));
  c.optimizer.lr = json_field<double>(o, "lr", file);
  c.optimizer.rms_decay = json_field<double>(o, "rms_decay", file);
  c.optimizer.beta1 = json_field<double>(o, "beta1", file);
  c.optimizer.beta2 = json_field<double>(o, "beta2", file);
  c.optimizer.eps = json_field<double>(o, "eps", file);
  c.optimizer.weight_decay = json_field<double>(o, "weight_decay", file);
  c.optimizer.clip_norm = json_field<double>(o, "clip_norm", file);
  c.seq = json_field<int>(j, "seq", file);
  c.batch = json_field<int>(j, "batch", file);
  c.steps = json_field<long>(j, "steps", file);
  c.val_every = json_field<int>(j, "val_every", file);
  c.checkpoint_every = json_field<int>(j, "checkpoint_every", file);
  c.log_every = json_field<int>(j, "log_every", file);
  c.val_windows = json_field<int>(j, "val_windows", file);
  c.seed = json_field<std::uint64_t>(j, "seed", file);
  c.tbptt = j.value("tbptt", false);
  c.input_noise = j.value("input_noise", 0.0);
  c.auto_condition = j.value("auto_condition", 0);
  c.dropout = j.value("dropout", 0.0);
  if (j.contains("init") && j["init"].is_string()) c.init = j["init"].get<std::string>();
  c.coords = model::coordinates_from_json(j, file);
  if (j.contains("augment")) c.augment = augment_from_json(j["augment"], file);
  c.partner = model::partner_roles_from_json(j, file);
  c.vocabulary = model::vocabulary_from_json(j, file);
  c.bf16 = j.value("bf16", false);
  return c;
}

}  // namespace chor::train
