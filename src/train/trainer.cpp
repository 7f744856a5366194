#include "train/trainer.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <functional>

#include <fmt/format.h>

#include "common/atomic_file.hpp"
#include "common/errors.hpp"
#include "common/fnv1a.hpp"
#include "train/dropout.hpp"
#include "train/gradient_reducer.hpp"
#include "train/step.hpp"
#include "train/symbols.hpp"
#include "train/partner_frames.hpp"
#include "train/run_folder.hpp"
#include "train/starting_point.hpp"
#include "train/training_input.hpp"
#include "train/vocabulary_objective.hpp"
#include "train/windows.hpp"

namespace chor::train {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// ---------------------------------------------------------------- what a run reads

// The corpus training reads: `recorded` with config.augment's copies of its
// training clips (motion/augment.hpp) in `storage`, or `recorded` itself.
// Every rank builds the same (a pure function of corpus, options and seed);
// a mirror map missing on one node fails there and PeerFailed elsewhere.
const Corpus& with_augmentation(const Corpus& recorded, const TrainConfig& config, Collective& comm, Corpus& storage) {
  if (!config.augment.any()) return recorded;
  on_every_rank(comm, [&] { storage = augment_corpus(recorded, config.augment, config.seed); });
  return storage;
}

// ParameterError unless `config` fits frames of `dims` values and a job of `ranks`.
void check_config(const TrainConfig& config, const ModelFrames& frames, int ranks) {
  if (config.model.read_width() != frames.dims || config.model.condition != frames.condition)
    throw ParameterError(fmt::format("the model reads {} values a frame ({} observed), the corpus has {} ({}) in {} "
                                     "coordinates",
                                     config.model.read_width(), config.model.condition, frames.dims, frames.condition,
                                     to_string(config.coords)));
  config.validate();
  if (config.bf16 && !nn::bf16_training_available(config.model))
    throw ParameterError(nn::bf16_training_refusal(config.model));
  if (config.batch < ranks)
    throw ParameterError(fmt::format("--batch {}: fewer windows than the job's {} ranks (each rank takes a share of "
                                     "every batch)",
                                     config.batch, ranks));
}

// What the network reads of the corpus: its clips in the run's coordinates,
// or, for a partner model, each couple's follower beside its leader. World
// frames are the corpus itself: only other coordinates need a converted copy.
ModelFrames run_frames(const Corpus& corpus, const std::string& corpus_path, const TrainConfig& config) {
  if (!config.partner) return model_frames(corpus, FrameCodec(config.coords, corpus.skeleton, corpus_path));
  return partner_frames(corpus, config.coords, *config.partner, corpus_path);
}

Sequences training_sequences(const ModelFrames& frames, const std::string& corpus_path) {
  Sequences train_seqs = normalized_sequences(frames, Split::Train);
  if (train_seqs.frames.empty()) throw ParameterError(fmt::format("{}: the corpus has no training clips", corpus_path));
  return train_seqs;
}

// ---------------------------------------------------------------- pieces of a step

// A lane that starts a new clip starts from the zero state.
void reset_lanes(nn::RecurrentState<float>& carried, const std::vector<bool>& restarted, int hidden) {
  for (std::size_t l = 0; l < carried.h.size(); ++l)
    for (std::size_t b = 0; b < restarted.size(); ++b)
      if (restarted[b]) {
        std::fill_n(carried.h[l].begin() + static_cast<std::ptrdiff_t>(b * hidden), hidden, 0.f);
        std::fill_n(carried.c[l].begin() + static_cast<std::ptrdiff_t>(b * hidden), hidden, 0.f);
      }
}

json log_line(const StepReport& r, int dims, double lr, int ranks) {
  json line = {{"step", r.step},          {"loss", r.loss},       {"loss_per_dim", r.loss / dims},
               {"grad_norm", r.grad_norm}, {"frames_per_s", r.frames_per_s}, {"elapsed_s", r.elapsed_s},
               {"lr", lr}};
  if (r.val_nll) {
    line["val_nll"] = *r.val_nll;
    line["val_nll_per_dim"] = *r.val_nll / dims;
  }
  if (r.val_mse) line["val_mse"] = *r.val_mse;
  if (r.kl) line["kl"] = *r.kl;
  if (r.beta) line["beta"] = *r.beta;
  if (r.val_kl) line["val_kl"] = *r.val_kl;
  if (ranks > 1) {
    line["ranks"] = ranks;
    line["exchange_wait_s"] = r.exchange_wait_s;
  }
  return line;
}

// ---------------------------------------------------------------- checkpoints in a job

// Every lane's state on rank 0, in lane order (shards are contiguous in rank order).
nn::RecurrentState<float> gather_lanes(Collective& comm, const nn::RecurrentState<float>& mine) {
  if (comm.size() == 1) return mine;
  nn::RecurrentState<float> all;
  for (std::size_t l = 0; l < mine.h.size(); ++l) {
    all.h.push_back(comm.gather(mine.h[l]));
    all.c.push_back(comm.gather(mine.c[l]));
  }
  return all;
}

// Every rank must hold rank 0's weights and sampler after each step; checked at checkpoints.
void check_agreement(Collective& comm, long step, const std::vector<float>& params, const std::string& rng) {
  const auto mine = [&] {
    return fnv1a(rng.data(), rng.size(), fnv1a(params.data(), params.size() * sizeof(float)));
  };
  require_rank0s(comm, mine, [&] {
    return TrainingError(fmt::format("step {}: {}'s weights or window sampler differ from rank 0's", step, comm.where()));
  });
}

// ---------------------------------------------------------------- the loop

// One rank's training from its starting point: the weights, optimizer and
// sampler it moves on, and the buffers every step reuses. The members keep the
// names they had as train()'s locals. It cannot be copied or moved:
// gradients_ready calls back into its reducer.
struct TrainingLoop {
  Collective& comm;
  const bool lead;  // writes the run folder and reports
  const TrainConfig& config;
  const fs::path& run;
  const nn::ModelLayout& layout;
  const Shard shard;
  WindowSampler& sampler;
  const WindowSet& val_set;
  VocabularyObjective* vocabulary;  // a vocabulary's VAE; null: chor-rnn's loss
  std::vector<float> params;
  OptimizerState opt;
  RunState state;
  // Truncated BPTT: the state each of this rank's lanes carries into its next window.
  nn::RecurrentState<float> carried;
  std::vector<bool> restarted;
  const fs::path latest;
  nn::ModelWorkspace<float> ws;
  nn::LayerDropout<float> dropout;  // empty unless config.dropout > 0
  std::vector<float> grads, batch, noisy, conditioned;
  GradientReducer reducer;
  nn::GradientsReady gradients_ready;  // data-parallel: starts the sums during the backward pass
  std::ofstream log;

  TrainingLoop(Collective& comm, const TrainConfig& config, const fs::path& run, const nn::ModelLayout& layout,
               WindowSampler& sampler, const WindowSet& val_set, VocabularyObjective* vocabulary, StartingPoint start,
               bool resume, std::size_t bucket_bytes);
  TrainingLoop(const TrainingLoop&) = delete;
  TrainingLoop& operator=(const TrainingLoop&) = delete;

  // Steps on to config.steps, `report` after each on rank 0.
  void run_steps(const std::function<void(const StepReport&)>& report);
  // The final weights beside the baselines, written to run/metrics.json.
  RunMetrics finish(const Sequences& train_seqs, const Corpus& corpus);

 private:
  StepReport train_step(long step, std::chrono::steady_clock::time_point t0);
  void validate(long step, StepReport& r);
  void checkpoint(long step);
  RunMetrics finish_vocabulary(RunMetrics metrics, const Sequences& train_seqs, const Corpus& corpus);
  void write_final(const nlohmann::json& metrics);
};

TrainingLoop::TrainingLoop(Collective& comm, const TrainConfig& config, const fs::path& run,
                           const nn::ModelLayout& layout, WindowSampler& sampler, const WindowSet& val_set,
                           VocabularyObjective* vocabulary, StartingPoint start, bool resume, std::size_t bucket_bytes)
    : comm(comm),
      lead(comm.rank() == 0),
      config(config),
      run(run),
      layout(layout),
      shard(shard_of(config.batch, comm.rank(), comm.size())),
      sampler(sampler),
      val_set(val_set),
      vocabulary(vocabulary),
      params(std::move(start.params)),
      opt(std::move(start.opt)),
      state(std::move(start.state)),
      carried(lanes_of(start.carried, shard, config.model.hidden)),
      latest(run / "checkpoints" / "latest"),
      grads(params.size()),
      reducer(comm, params.size(), bucket_bytes / sizeof(float), static_cast<double>(shard.count) / config.batch) {
  if (resume) {
    sampler.set_rng_state(state.rng);
    sampler.set_lanes(state.lanes);
  }
  if (comm.size() > 1) gradients_ready = [&](std::size_t offset) { reducer.ready_from(offset); };
  ws.bf16 = config.bf16;
  if (lead) log.open(run / "log.jsonl", std::ios::app);
}

void TrainingLoop::run_steps(const std::function<void(const StepReport&)>& report) {
  const auto t0 = std::chrono::steady_clock::now();
  for (long step = state.step + 1; step <= config.steps; ++step) {
    StepReport r = train_step(step, t0);
    state.step = step;
    if (step % config.val_every == 0 || step == config.steps) validate(step, r);
    if (step % config.checkpoint_every == 0 || step == config.steps) checkpoint(step);
    if (lead && (step % config.log_every == 0 || r.val_mse || step == config.steps))
      log << log_line(r, config.model.input, config.optimizer.lr, comm.size()).dump() << "\n" << std::flush;
    if (lead) report(r);
  }
}

// Forward, backward, the job's sums and the update: the step's report, not yet validated.
StepReport TrainingLoop::train_step(long step, std::chrono::steady_clock::time_point t0) {
  const auto s0 = std::chrono::steady_clock::now();
  if (config.tbptt) {
    sampler.sample_sequential(config.batch, batch, restarted, shard);
    reset_lanes(carried, restarted, config.model.hidden);
  } else {
    sampler.sample(config.batch, batch, shard);
  }
  // Auto-conditioning's feedback passes are inference: they read the network undropped. (A vocabulary's decoder
  // gets its own, in its objective.)
  const float* read =
      vocabulary ? nullptr : network_input(layout, params.data(), batch, config, step, shard, ws, conditioned, noisy);
  draw_dropout_masks(config, step, shard, dropout);
  StepState now{layout, params, grads, opt, ws};
  nn::VaeLoss vae;
  const std::function<double(const float*, float*)> objective = [&](const float* p, float* g) {
    vae = vocabulary->loss(p, batch.data(), shard, step, g);
    return vae.loss;
  };
  const StepInput in{batch.data(), config.seq, shard.count, static_cast<double>(shard.count) / config.batch,
                     config.tbptt ? &carried : nullptr, read, &dropout, vocabulary ? &objective : nullptr};
  auto stop_on_nan = [&](const StepResult& s) {
    if (std::isfinite(s.loss) && std::isfinite(s.grad_norm)) return;
    // Every rank has the same sums, so every rank stops here: rank 0 says why.
    comm.failure_agreed = true;
    if (!lead) throw PeerFailed(0);
    throw TrainingError(fmt::format("step {}: the loss is {} (gradient norm {}); training stopped. The last good "
                                    "checkpoint is {} (step {})",
                                    step, s.loss, s.grad_norm, latest.string(), state.step));
  };
  const StepResult done = training_step(now, config.optimizer, in, comm, reducer, gradients_ready, stop_on_nan);
  const auto s1 = std::chrono::steady_clock::now();
  StepReport r;
  r.step = step;
  r.steps = config.steps;
  r.loss = done.loss;
  r.grad_norm = done.grad_norm;
  r.frames_per_s = config.batch * config.seq / std::chrono::duration<double>(s1 - s0).count();
  r.elapsed_s = std::chrono::duration<double>(s1 - t0).count();
  r.exchange_wait_s = done.exchange_s;
  if (vocabulary) r.kl = vae.kl, r.beta = vocabulary->beta_at(step);
  return r;
}

// The held-out windows' NLL and MSE into `r`; a new best is saved.
void TrainingLoop::validate(long step, StepReport& r) {
  ValidationMetrics vm;
  double val = NAN;
  if (vocabulary) {  // judged by its bound, NLL + KL / P, with each phrase's posterior mean
    const VocabularyMetrics m = vocabulary->metrics(params, val_set, shard.count, false, comm);
    vm.nll = m.nll;
    val = m.bound(vocabulary->layout().config.phrase);
    if (m.windows > 0) r.val_kl = m.kl;
  } else {
    vm = metrics_on(layout, params, val_set, shard.count, false, comm);
    // The MDN is judged by its NLL, the regression baseline by its MSE.
    val = layout.head.kind == nn::HeadKind::Mdn ? vm.nll : vm.mse;
    if (vm.windows > 0) r.val_mse = vm.mse;
  }
  if (std::isfinite(val)) {
    if (layout.head.kind == nn::HeadKind::Mdn) r.val_nll = vocabulary ? vm.nll : val;
    if (val < state.best_val) {
      state.best_val = val;
      state.best_step = step;
      r.best = true;
      on_every_rank(comm, [&] {
        if (lead) save_best(run, layout, params, step, val);
      });
    }
  }
}

// checkpoints/latest after checking that every rank agrees; a stopped job says how to resume.
void TrainingLoop::checkpoint(long step) {
  state.rng = sampler.rng_state();
  state.lanes = sampler.lanes();
  check_agreement(comm, step, params, state.rng);
  const nn::RecurrentState<float> lanes = gather_lanes(comm, carried);
  on_every_rank(comm, [&] {
    if (lead) save_latest(run, layout, params, opt, state, lanes);
  });
  comm.set_stop_note(fmt::format("The last checkpoint, step {}, is in {}: chor train --resume -o {} continues it "
                                 "(with any number of ranks).",
                                 step, latest.string(), run.string()));
}

RunMetrics TrainingLoop::finish(const Sequences& train_seqs, const Corpus& corpus) {
  RunMetrics metrics = baselines_on(train_seqs, val_set);
  metrics.step = state.step;
  if (vocabulary) return finish_vocabulary(metrics, train_seqs, corpus);
  metrics.model = metrics_on(layout, params, val_set, shard.count, false, comm);
  // As many training windows: the train/validation gap.
  metrics.model_on_training =
      metrics_on(layout, params, window_set(train_seqs, config.seq, config.val_windows), shard.count, false, comm);
  write_final(to_json(metrics));
  return metrics;
}

// A vocabulary's final figures: its held-out NLL with each phrase's own code, a shuffled one and zero, KL and
// the active units, and the same NLL and KL on as many training windows, in metrics.json's "vocabulary".
RunMetrics TrainingLoop::finish_vocabulary(RunMetrics metrics, const Sequences& train_seqs, const Corpus& corpus) {
  const VocabularyMetrics held_out = vocabulary->metrics(params, val_set, shard.count, true, comm);
  const VocabularyMetrics training = vocabulary->metrics(
      params, window_set(train_seqs, config.seq, config.val_windows), shard.count, false, comm);
  metrics.model.nll = held_out.nll;
  metrics.model.windows = held_out.windows;
  metrics.model_on_training.nll = training.nll;
  metrics.model_on_training.windows = training.windows;
  json out = to_json(metrics);
  out["vocabulary"] = to_json(held_out);
  out["vocabulary"]["training"] = {{"nll", training.nll}, {"kl_per_phrase", training.kl}};
  write_final(out);
  on_every_rank(comm, [&] {  // the symbols, from the weights the verbs read: the best
    if (!lead) return;
    const model::VocabularyShape& shape = *config.vocabulary;
    const std::vector<float> best = model::load_model(run, "best").params;
    const PhraseCodes codes = phrase_codes(vocabulary->layout(), best, train_seqs, config.batch);
    model::Vocabulary symbols = learn_symbols(codes, shape.symbols, config.seed, vocabulary->fps(), shape.phrase_frames);
    add_prototype_phrases(corpus, symbols);
    model::save_vocabulary(run, symbols);
  });
  return metrics;
}

void TrainingLoop::write_final(const json& metrics) {
  on_every_rank(comm, [&] {
    if (!lead) return;
    // Without held-out windows, the last weights are the best we know.
    if (!fs::exists(run / "checkpoints" / "best")) save_best(run, layout, params, state.step, state.best_val);
    write_file_atomic(run / "metrics.json", metrics.dump(1) + "\n");
  });
}

}  // namespace

RunMetrics train(const Corpus& recorded, const std::string& corpus_path, const TrainConfig& config, const fs::path& run,
                 bool resume, const std::function<void(const StepReport&)>& report, const DataParallel& parallel) {
  Collective& comm = parallel.comm ? *parallel.comm : single_process();
  Corpus augmented;  // positions, before any conversion: every coordinate system reads the copies
  const Corpus& imported = with_augmentation(recorded, config, comm, augmented);
  ModelFrames frames = run_frames(imported, corpus_path, config);
  init_normalization(comm, config, run, resume, frames.normalization);
  check_config(config, frames, comm.size());
  std::optional<VocabularyObjective> vocabulary;
  if (config.vocabulary) vocabulary.emplace(config, imported.fps);
  const nn::ModelLayout layout = vocabulary ? vocabulary->layout().whole : nn::make_layout(config.model);
  const Sequences train_seqs = training_sequences(frames, corpus_path);
  WindowSampler sampler(train_seqs, config.seq + 1, config.seed);
  const WindowSet val_set = validation_set(frames, config.seq, config.val_windows);
  StartingPoint start = start_run(comm, layout, config, frames.normalization, run, resume, [&] {
    // A partner run's skeleton and stiff joints are one dancer's.
    if (config.partner) {
      json out =
          run_config(dancers_corpus(imported), dancers_corpus(recorded), frames.normalization, corpus_path, config);
      out["partner_reach_m"] = couple_reach(recorded);
      return out;
    }
    return run_config(imported, recorded, frames.normalization, corpus_path, config);
  });
  TrainingLoop loop(comm, config, run, layout, sampler, val_set, vocabulary ? &*vocabulary : nullptr, std::move(start),
                    resume, parallel.bucket_bytes);
  loop.run_steps(report);
  return loop.finish(train_seqs, imported);
}

}  // namespace chor::train
