#include "model/run_folder.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>

#include <fmt/format.h>

#include "common/errors.hpp"
#include "common/json_field.hpp"
#include "model/run_config.hpp"
#include "motion/clip_store.hpp"

namespace chor::model {

namespace fs = std::filesystem;
using nlohmann::json;

std::uint64_t parse_count(const std::string& text, const std::string& file, const char* field) {
  std::uint64_t v = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || end != text.data() + text.size())
    throw InputError(file, 0, field, fmt::format("'{}' is not a whole number", text));
  return v;
}

LoadedModel load_model(const fs::path& run, const std::string& which) {
  const fs::path cfg = run / "config.json";
  if (!fs::exists(cfg)) throw InputError(run.string(), 0, "", "not a chor run folder (no config.json)");
  LoadedModel m;
  m.config = read_json_file(cfg);
  if (json_field<std::string>(m.config, "format", cfg.string()) != "chor.run")
    throw InputError(cfg.string(), 0, "format", "is not 'chor.run'");
  const json& train = json_field<json>(m.config, "train", cfg.string());
  const nn::ModelConfig model = model_config_from_json(train, cfg.string());
  // A vocabulary's file holds its encoder beside the decoder (nn/vae.hpp's whole layout).
  const std::optional<VocabularyShape> vocabulary = vocabulary_from_json(train, cfg.string());
  m.layout = vocabulary ? nn::make_vae_layout(vae_config(model, *vocabulary)).whole : nn::make_layout(model);
  m.checkpoint = which;
  fs::path weights = run / "checkpoints" / which / "model.safetensors";
  // A run stopped (or still training) before its first validation has no best
  // yet. Its latest weights serve, but whoever asked for best must hear it.
  if (!fs::exists(weights) && which == "best" && fs::exists(run / "checkpoints" / "latest" / "model.safetensors")) {
    m.checkpoint = "latest";
    weights = run / "checkpoints" / m.checkpoint / "model.safetensors";
    fmt::print(stderr, "chor: note: {} has no checkpoints/best yet (written at its first validation and at the end of "
                       "training): loading checkpoints/latest\n", run.string());
  }
  const SafeTensorsFile f = load_safetensors(weights);
  m.params = params_from_file(m.layout, f, weights.string());
  const auto it = f.metadata.find("step");
  m.step = it == f.metadata.end() ? 0 : static_cast<long>(parse_count(it->second, weights.string(), "step"));
  return m;
}

std::vector<float> params_from_file(const nn::ModelLayout& layout, const SafeTensorsFile& f, const std::string& file) {
  std::vector<float> params(layout.parameters);
  for (const nn::TensorInfo& t : layout.tensors) {
    const SafeTensor* st = f.find(t.name);
    if (!st) throw InputError(file, 0, t.name, "tensor missing");
    if (st->shape != t.shape) throw InputError(file, 0, t.name, "shape differs from config.json's model");
    const std::vector<float> v = as_f32(*st, file);
    std::copy(v.begin(), v.end(), params.begin() + static_cast<std::ptrdiff_t>(t.offset));
  }
  for (float p : params)
    if (!std::isfinite(p)) throw InputError(file, 0, "", "parameters contain NaN or infinity");
  return params;
}

}  // namespace chor::model
