#include "model/run_config.hpp"

#include <fmt/format.h>

#include "common/errors.hpp"
#include "common/json_field.hpp"

namespace chor::model {

using nlohmann::json;

nn::ModelConfig model_config_from_json(const json& train, const std::string& file) {
  const json m = json_field<json>(train, "model", file);
  nn::ModelConfig c{json_field<int>(m, "input", file),         json_field<int>(m, "hidden", file),
                    json_field<int>(m, "layers", file),        json_field<int>(m, "mixtures", file),
                    json_field<bool>(m, "diagonal_sigma", file), json_field<double>(m, "sigma_min", file)};
  const std::string target = m.value("target", "absolute");
  if (target != "absolute" && target != "delta") throw InputError(file, 0, "target", "must be absolute or delta");
  c.delta = target == "delta";
  const std::string loss = m.value("loss", "mdn");
  if (loss != "mdn" && loss != "mse") throw InputError(file, 0, "loss", "must be mdn or mse");
  c.head = loss == "mdn" ? nn::HeadKind::Mdn : nn::HeadKind::Mse;
  if (m.contains("condition")) c.condition = json_field<int>(m, "condition", file);  // absent: none
  return c;
}

json to_json(const nn::ModelConfig& m) {
  json out = {{"input", m.input}, {"hidden", m.hidden}, {"layers", m.layers}, {"mixtures", m.mixtures},
              {"diagonal_sigma", m.diagonal_sigma}, {"sigma_min", m.sigma_min}, {"cell", "peephole"},
              {"target", m.delta ? "delta" : "absolute"}, {"loss", m.head == nn::HeadKind::Mdn ? "mdn" : "mse"}};
  // Only a model that reads a condition says so: other runs' config.json stay as they were.
  if (m.condition > 0) out["condition"] = m.condition;
  return out;
}

Coordinates coordinates_from_json(const json& train, const std::string& file) {
  const std::string coords = train.value("coordinates", "world");
  const auto parsed = parse_coordinates(coords);
  if (!parsed) throw InputError(file, 0, "train.coordinates", fmt::format("'{}' is not {}", coords, kCoordinateNames));
  return *parsed;
}

std::optional<PartnerRoles> partner_roles_from_json(const json& train, const std::string& file) {
  if (!train.contains("partner")) return std::nullopt;
  const json p = json_field<json>(train, "partner", file);
  const std::string leader = json_field<std::string>(p, "leader", file);
  const std::string input = json_field<std::string>(p, "leader_input", file);
  if (leader != "a" && leader != "b") throw InputError(file, 0, "train.partner.leader", "must be a or b");
  if (input != "observed" && input != "zeroed")
    throw InputError(file, 0, "train.partner.leader_input", "must be observed or zeroed");
  PartnerRoles r;
  r.leader = leader == "a" ? 0 : 1;
  r.leader_zeroed = input == "zeroed";
  const std::string root = p.contains("follower_root") ? json_field<std::string>(p, "follower_root", file) : "integrated";
  if (root != "integrated" && root != "leader")
    throw InputError(file, 0, "train.partner.follower_root", "must be integrated or leader");
  r.root_from_leader = root == "leader";
  const std::string velocity =
      p.contains("follower_velocity") ? json_field<std::string>(p, "follower_velocity", file) : "own";
  if (velocity != "own" && velocity != "leader")
    throw InputError(file, 0, "train.partner.follower_velocity", "must be own or leader");
  r.velocity_from_leader = velocity == "leader";
  return r;
}

json to_json(const PartnerRoles& r) {
  json out = {{"leader", r.leader == 0 ? "a" : "b"}, {"leader_input", r.leader_zeroed ? "zeroed" : "observed"}};
  if (r.root_from_leader) out["follower_root"] = "leader";
  if (r.velocity_from_leader) out["follower_velocity"] = "leader";
  return out;
}

nn::VaeConfig vae_config(const nn::ModelConfig& frame, const VocabularyShape& shape) {
  nn::VaeConfig v;
  v.decoder = frame;
  v.decoder.condition = shape.latent;
  v.encoder_hidden = shape.encoder_hidden;
  v.phrase = shape.phrase_frames;
  v.bidirectional = shape.bidirectional;
  return v;
}

std::optional<VocabularyShape> vocabulary_from_json(const json& train, const std::string& file) {
  if (!train.contains("vocabulary")) return std::nullopt;
  const json v = json_field<json>(train, "vocabulary", file);
  VocabularyShape s;
  s.latent = json_field<int>(v, "latent", file);
  s.encoder_hidden = json_field<int>(v, "encoder_hidden", file);
  s.phrase_frames = json_field<int>(v, "phrase_frames", file);
  s.bidirectional = json_field<bool>(v, "bidirectional", file);
  s.beta = json_field<double>(v, "beta", file);
  s.free_bits = json_field<double>(v, "free_bits", file);
  s.kl_anneal_steps = json_field<long>(v, "kl_anneal_steps", file);
  s.symbols = json_field<int>(v, "symbols", file);
  if (s.symbols < 1) throw InputError(file, 0, "train.vocabulary.symbols", "must be at least 1");
  if (s.latent <= 0) throw InputError(file, 0, "train.vocabulary.latent", "must be at least 1");
  if (s.phrase_frames < 2) throw InputError(file, 0, "train.vocabulary.phrase_frames", "must be at least 2");
  if (s.encoder_hidden <= 0) throw InputError(file, 0, "train.vocabulary.encoder_hidden", "must be at least 1");
  return s;
}

json to_json(const VocabularyShape& s) {
  return {{"latent", s.latent},       {"encoder_hidden", s.encoder_hidden}, {"phrase_frames", s.phrase_frames},
          {"bidirectional", s.bidirectional}, {"beta", s.beta},           {"free_bits", s.free_bits},
          {"kl_anneal_steps", s.kl_anneal_steps}, {"symbols", s.symbols}};
}

}  // namespace chor::model
