#include "model/model.hpp"

#include <cmath>
#include <optional>

#include <fmt/format.h>

#include "common/errors.hpp"
#include "common/json_field.hpp"
#include "model/partner_encoding.hpp"
#include "model/run_config.hpp"
#include "motion/clip_store.hpp"

namespace chor::model {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::vector<float> float_list(const json& normalization, const char* key, std::size_t size, const std::string& file) {
  const auto values = json_field<std::vector<float>>(normalization, key, file);
  if (values.size() != size)
    throw InputError(file, 0, fmt::format("normalization.{}", key),
                     fmt::format("has {} values, the model reads {}", values.size(), size));
  for (float v : values)
    if (!std::isfinite(v)) throw InputError(file, 0, fmt::format("normalization.{}", key), "holds a non-finite value");
  return values;
}

// config.json's stiff_joints as flags per joint; none when it has none.
std::vector<bool> stiff_joints_of(const json& config, const Skeleton& skeleton, const std::string& file) {
  const auto it = config.find("stiff_joints");
  if (it == config.end()) return {};
  if (!it->is_array()) throw InputError(file, 0, "stiff_joints", "must be a list of joint names");
  std::vector<bool> stiff(skeleton.size(), false);
  for (const json& name : *it) {
    const auto j = name.is_string() ? skeleton.find(name.get<std::string>()) : std::nullopt;
    if (!j) throw InputError(file, 0, "stiff_joints", fmt::format("{} is not a joint of the skeleton", name.dump()));
    stiff[*j] = true;
  }
  return stiff;
}

// A partner model reads its leader's joints beside its own frame (partner_encoding.hpp).
void partner_of_config(const json& config, const std::string& file, Model& m) {
  const std::optional<PartnerRoles> roles = partner_roles_from_json(json_field<json>(config, "train", file), file);
  if (roles) {
    if (m.coords == Coordinates::Rotations) throw InputError(file, 0, "train.coordinates", kRotationsPartner);
    PartnerModel& p = m.partner.emplace(PartnerModel{*roles});
    p.velocity_from_leader = roles->velocity_from_leader && !roles->leader_zeroed;  // baseline 1 hears nothing
    if (config.contains("partner_reach_m")) {
      p.reach_m = json_field<double>(config, "partner_reach_m", file);
      if (!(p.reach_m >= 0) || !std::isfinite(p.reach_m))
        throw InputError(file, 0, "partner_reach_m", "must be a distance of 0 m or more");
    }
  }
  // A vocabulary's decoder reads its phrase's code, not a leader.
  const int condition = m.vocabulary ? 0 : m.network.layout.config.condition;
  const bool partner = m.partner.has_value();
  if (partner != (condition > 0) || (partner && condition != static_cast<int>(m.skeleton.size() * 3)))
    throw InputError(file, 0, "train.model.condition",
                     fmt::format("a {} model reading {} values of a leader: a partner reads every joint of it",
                                 partner ? "partner" : "solo", condition));
}

}  // namespace

Model load_run(const fs::path& run, const std::string& checkpoint) {
  if (checkpoint != "best" && checkpoint != "latest")
    throw ParameterError(fmt::format("--checkpoint: '{}' is not best or latest", checkpoint));
  const std::string file = (run / "config.json").string();
  Model m;
  m.run = run;
  try {
    m.network = load_model(run, checkpoint);
  } catch (const ParameterError& e) {  // a config.json whose model cannot be built
    throw InputError(file, 0, "train.model", e.what());
  }
  m.checkpoint = m.network.checkpoint;
  const json& config = m.network.config;
  m.fps = json_field<double>(config, "fps", file);
  if (!(m.fps > 0) || !std::isfinite(m.fps)) throw InputError(file, 0, "fps", "must be a positive number");
  const json skeleton = json_field<json>(config, "skeleton", file);
  m.skeleton = skeleton_from_json(skeleton, file);
  m.skeleton_name = skeleton.value("name", "native");
  m.vocabulary = vocabulary_from_json(json_field<json>(config, "train", file), file);
  const std::size_t values = static_cast<std::size_t>(m.network.layout.config.input);
  const std::size_t reads = m.vocabulary ? values : static_cast<std::size_t>(m.network.layout.config.read_width());
  m.coords = coordinates_from_json(json_field<json>(config, "train", file), file);
  const FrameCodec codec(m.coords, m.skeleton, file);
  partner_of_config(config, file, m);
  const int own = own_width(codec, m.partner && m.partner->root_from_leader);
  if (values != static_cast<std::size_t>(own))
    throw InputError(file, 0, "skeleton",
                     fmt::format("has {} joints, whose {} frames hold {} values; the model reads {} a frame",
                                 m.skeleton.size(), to_string(m.coords), own, values));
  m.root = codec.root();
  const json normalization = json_field<json>(config, "normalization", file);
  m.normalization.mean = float_list(normalization, "mean", reads, file);
  m.normalization.std = float_list(normalization, "std", reads, file);
  for (float s : m.normalization.std)
    if (!(s > 0)) throw InputError(file, 0, "normalization.std", "holds a value that is not positive");
  if (m.vocabulary) {  // its decoder reads the codes as they are
    m.normalization.mean.resize(static_cast<std::size_t>(m.network.layout.config.read_width()), 0.0f);
    m.normalization.std.resize(static_cast<std::size_t>(m.network.layout.config.read_width()), 1.0f);
  }
  m.stiff_joints = stiff_joints_of(config, m.skeleton, file);
  return m;
}

}  // namespace chor::model
