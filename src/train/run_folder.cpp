#include "train/run_folder.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>

#include <fmt/format.h>

#include "common/atomic_file.hpp"
#include "common/errors.hpp"
#include "common/json_field.hpp"
#include "model/run_folder.hpp"
#include "motion/clip_store.hpp"
#include "motion/pose.hpp"

namespace chor::train {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

SafeTensorsFile params_file(const nn::ModelLayout& layout, const std::vector<float>& params, long step) {
  SafeTensorsFile f;
  for (const nn::TensorInfo& t : layout.tensors) f.tensors.push_back(make_f32(t.name, t.shape, params.data() + t.offset));
  f.metadata["format"] = "chor.model";
  f.metadata["step"] = std::to_string(step);
  return f;
}

SafeTensorsFile recurrent_file(const nn::RecurrentState<float>& carried) {
  SafeTensorsFile f;
  for (std::size_t l = 0; l < carried.h.size(); ++l) {
    f.tensors.push_back(make_f32(fmt::format("h.{}", l), {carried.h[l].size()}, carried.h[l].data()));
    f.tensors.push_back(make_f32(fmt::format("c.{}", l), {carried.c[l].size()}, carried.c[l].data()));
  }
  return f;
}

// The joints the recorded training dance keeps straight (pose.hpp), by name:
// generation's rigid body keeps them straight whatever a short prime does.
json stiff_joint_names(const Corpus& recorded) {
  std::vector<const Clip*> clips;
  for (const CorpusClip& c : recorded.clips)
    if (c.split == Split::Train) clips.push_back(&c.clip);
  const std::vector<bool> stiff = stiff_joints(clips);
  json names = json::array();
  for (std::size_t j = 0; j < stiff.size(); ++j)
    if (stiff[j]) names.push_back(recorded.skeleton.names[j]);
  return names;
}

}  // namespace

// ---------------------------------------------------------------- config.json

json run_config(const Corpus& corpus, const Corpus& recorded, const Normalization& normalization,
                const std::string& corpus_path, const TrainConfig& config) {
  json skeleton = skeleton_to_json(corpus.skeleton);
  skeleton["name"] = corpus.skeleton_name;
  return {{"format", "chor.run"},
          {"version", 1},
          {"corpus", corpus_path},
          {"fps", corpus.fps},
          {"skeleton", skeleton},
          {"normalization", {{"mean", normalization.mean}, {"std", normalization.std}}},
          {"stiff_joints", stiff_joint_names(recorded)},
          {"kind", config.vocabulary ? "vocabulary" : config.partner ? "partner" : "solo"},
          {"train", to_json(config)}};
}

// ---------------------------------------------------------------- checkpoints

json to_json(const RunState& s) {
  json lanes = json::array();
  for (const WindowRef& l : s.lanes) lanes.push_back({l.clip, l.start});
  return {{"step", s.step}, {"rng", s.rng}, {"best_val_nll", std::isfinite(s.best_val) ? json(s.best_val) : json(nullptr)},
          {"best_step", s.best_step}, {"lanes", lanes}};
}

RunState run_state_from_json(const json& j, const std::string& file) {
  RunState s;
  s.step = json_field<long>(j, "step", file);
  s.rng = json_field<std::string>(j, "rng", file);
  if (!j.at("best_val_nll").is_null()) s.best_val = json_field<double>(j, "best_val_nll", file);
  s.best_step = json_field<long>(j, "best_step", file);
  for (const auto& l : j.value("lanes", json::array())) {
    const auto v = l.get<std::vector<std::size_t>>();
    if (v.size() != 2) throw InputError(file, 0, "lanes", "each lane is [clip, start]");
    s.lanes.push_back({v[0], v[1]});
  }
  return s;
}

OptimizerState load_optimizer(const fs::path& file, std::size_t n) {
  const SafeTensorsFile f = load_safetensors(file);
  OptimizerState s;
  for (const char* name : {"first_moment", "second_moment"}) {
    const SafeTensor* t = f.find(name);
    if (!t) continue;
    std::vector<float> v = as_f32(*t, file.string());
    if (v.size() != n) throw InputError(file.string(), 0, name, "size differs from the model's");
    (std::string(name) == "first_moment" ? s.first : s.second) = std::move(v);
  }
  const auto it = f.metadata.find("optimizer_step");
  if (it == f.metadata.end()) throw InputError(file.string(), 0, "optimizer_step", "missing from the metadata");
  s.step = model::parse_count(it->second, file.string(), "optimizer_step");
  return s;
}

nn::RecurrentState<float> recurrent_from_file(const fs::path& file, int layers, std::size_t size) {
  nn::RecurrentState<float> carried;
  if (!fs::exists(file)) return carried;
  const SafeTensorsFile f = load_safetensors(file);
  for (int l = 0; l < layers; ++l) {
    const SafeTensor* h = f.find(fmt::format("h.{}", l));
    const SafeTensor* c = f.find(fmt::format("c.{}", l));
    if (!h || !c) throw InputError(file.string(), 0, fmt::format("h.{}", l), "tensor missing");
    carried.h.push_back(as_f32(*h, file.string()));
    carried.c.push_back(as_f32(*c, file.string()));
    if (carried.h.back().size() != size || carried.c.back().size() != size)
      throw InputError(file.string(), 0, fmt::format("h.{}", l), fmt::format("must hold batch x hidden = {} values", size));
  }
  return carried;
}

void save_latest(const fs::path& run, const nn::ModelLayout& layout, const std::vector<float>& params,
                 const OptimizerState& opt, const RunState& state, const nn::RecurrentState<float>& carried) {
  build_directory_atomic(run / "checkpoints" / "latest", true, [&](const fs::path& dir) {
    if (!carried.h.empty()) save_safetensors(dir / "recurrent.safetensors", recurrent_file(carried));
    save_safetensors(dir / "model.safetensors", params_file(layout, params, state.step));
    SafeTensorsFile o;  // RMSProp keeps only the second moment; Adam both
    if (!opt.second.empty()) o.tensors.push_back(make_f32("second_moment", {opt.second.size()}, opt.second.data()));
    if (!opt.first.empty()) o.tensors.push_back(make_f32("first_moment", {opt.first.size()}, opt.first.data()));
    o.metadata["optimizer_step"] = std::to_string(opt.step);
    save_safetensors(dir / "optimizer.safetensors", o);
    write_file_atomic(dir / "state.json", to_json(state).dump(1) + "\n");
  });
}

void save_best(const fs::path& run, const nn::ModelLayout& layout, const std::vector<float>& params, long step,
               double val) {
  build_directory_atomic(run / "checkpoints" / "best", true, [&](const fs::path& dir) {
    save_safetensors(dir / "model.safetensors", params_file(layout, params, step));
    write_file_atomic(dir / "state.json", json{{"step", step}, {"val_nll", val}}.dump(1) + "\n");
  });
}

// ---------------------------------------------------------------- log.jsonl

void truncate_log(const fs::path& log, long step) {
  if (!fs::exists(log)) return;
  std::ifstream in(log);
  std::string line, kept;
  while (std::getline(in, line)) {
    try {
      if (json::parse(line).value("step", 0L) <= step) kept += line + "\n";
    } catch (const json::exception&) {  // a line cut by a crash
    }
  }
  write_file_atomic(log, kept);
}

}  // namespace chor::train
