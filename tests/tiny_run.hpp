// A tiny model trained briefly (well under a second): the verbs that load a
// run (generate, eval) need a real run folder, not good dance.
#pragma once
#include <filesystem>

#include <string>
#include <vector>

#include <fmt/format.h>

#include "motion/corpus.hpp"
#include "motion/import.hpp"
#include "train/trainer.hpp"
#include "test_util.hpp"

namespace chor::test {

inline nn::ModelConfig tiny_model() { return {.input = 75, .hidden = 16, .layers = 2, .mixtures = 3}; }

// The tiny model's training: 20 steps of 4 windows of 16 frames.
inline train::TrainConfig tiny_config(const nn::ModelConfig& model = tiny_model()) {
  train::TrainConfig c;
  c.model = model;
  c.seq = 16;
  c.batch = 4;
  c.steps = 20;
  c.val_every = 10;
  c.val_windows = 4;
  return c;
}

// A partner model's (issue 16) on a couple corpus: `model` reading the
// leader's 75 values beside its own, root-relative, `steps` steps, validated at the end.
inline train::TrainConfig tiny_partner_config(nn::ModelConfig model, long steps) {
  model.condition = 75;
  train::TrainConfig c = tiny_config(model);
  c.coords = Coordinates::RootRelative;
  c.partner = model::PartnerRoles{};
  c.batch = 8;
  c.steps = steps;
  c.val_every = static_cast<int>(steps);
  c.checkpoint_every = 1000;
  c.val_windows = 8;
  return c;
}

inline std::filesystem::path train_tiny_model(const Corpus& corpus, const std::filesystem::path& run,
                                              const nn::ModelConfig& model = tiny_model(),
                                              Coordinates coords = Coordinates::World) {
  train::TrainConfig c = tiny_config(model);
  c.model.input = FrameCodec(coords, corpus.skeleton, "corpus").width();  // 75 on kinect25, but 112 in rotations
  c.coords = coords;
  train::train(corpus, "corpus", c, run, false, [](const train::StepReport&) {});
  return run;
}

inline std::string salsa(const std::string& file) { return shared_data("cmu-dance/salsa/" + file).string(); }

inline ImportOptions salsa_options() {
  ImportOptions o;
  o.fps_in = {parse_fps_override("60")};
  return o;
}

// 20 s of one salsa take, its last fifth held out (short training runs).
inline const Corpus& short_salsa_corpus() {
  static const Corpus corpus = [] {
    const Clip whole = import_clip(salsa("02.bvh"), salsa_options());
    std::vector<Clip> clips = {slice_frames(whole, 0, 600)};
    return build_corpus(std::move(clips), {.val_fraction = 0.2, .mode = "chunks", .seed = 1}, "kinect25");
  }();
  return corpus;
}

// The tiny model on one real salsa take (generation and sessions).
inline std::filesystem::path train_tiny_run(const std::filesystem::path& dir, bool delta,
                                            Coordinates coords = Coordinates::World) {
  std::vector<Clip> clips = {import_clip(salsa("01.bvh"), salsa_options())};
  const Corpus corpus = build_corpus(std::move(clips), {.val_fraction = 0.2, .mode = "chunks", .seed = 1}, "kinect25");
  nn::ModelConfig model = tiny_model();
  model.delta = delta;
  return train_tiny_model(corpus, dir / fmt::format("{}-{}-run", delta ? "delta" : "absolute", to_string(coords)), model,
                          coords);
}

}  // namespace chor::test
