// chor train: a corpus -> a run folder with the model, checkpoints and a log.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include <fmt/format.h>

#include "cli/commands.hpp"
#include "common/atomic_file.hpp"
#include "common/errors.hpp"
#include "motion/corpus.hpp"
#include "motion/clip_store.hpp"
#include "model/model.hpp"
#include "model/partner_encoding.hpp"
#include "train/collective.hpp"
#include "train/job.hpp"
#include "train/partner_frames.hpp"
#include "train/trainer.hpp"
#include "train/windows.hpp"

namespace chor::cli {

namespace fs = std::filesystem;

namespace {

struct TrainArgs {
  std::string corpus, run, optimizer = "rmsprop", target = "absolute", loss = "mdn", coords = "world";
  std::string augment = "none", mirror_map, preset = "chor";
  bool partner = false;                                 // --partner: a partner model, in these roles
  std::string leader = "a", leader_input = "observed";
  std::string follower_root = "integrated";              // and where its floor position comes from
  std::string follower_velocity = "own";                 // and its velocity
  bool vocabulary = false;                               // --vocabulary: a recurrent VAE (issue 32), in this shape
  model::VocabularyShape vocab;
  double phrase_seconds = 1.0;
  bool unidirectional = false;
  train::TrainConfig config;
  bool resume = false, force = false, quiet = false;
  bool steps_given = false, seq_given = false;
  int bucket_mb = 4;  // data-parallel: gradients per sum
};

std::string duration(double seconds) {
  const long s = static_cast<long>(seconds + 0.5);
  if (s >= 3600) return fmt::format("{}h{:02d}m", s / 3600, (s / 60) % 60);
  if (s >= 60) return fmt::format("{}m{:02d}s", s / 60, s % 60);
  return fmt::format("{}s", s);
}

// A one-line progress bar on a terminal; plain lines at the log interval otherwise.
class Progress {
 public:
  Progress(bool quiet, int log_every) : tty_(isatty(STDERR_FILENO) != 0), quiet_(quiet), log_every_(log_every) {}

  void operator()(const train::StepReport& r) {
    if (r.val_nll) last_val_ = fmt::format("{:.3f}{}", *r.val_nll, r.best ? "*" : "");
    else if (r.val_mse) last_val_ = fmt::format("{:.4f}{}", *r.val_mse, r.best ? "*" : "");
    if (quiet_) return;
    fps_ = fps_ == 0 ? r.frames_per_s : 0.9 * fps_ + 0.1 * r.frames_per_s;
    const double eta = r.step > 0 ? r.elapsed_s / static_cast<double>(r.step - first_ + 1) * (r.steps - r.step) : 0;
    if (first_ == 0) first_ = r.step;
    const int width = 24, filled = static_cast<int>(width * r.step / std::max(1L, r.steps));
    const std::string line = fmt::format("step {:>6}/{} [{}{}] loss {:8.3f}  val {:>9}  {:7.0f} frames/s  ETA {}",
                                         r.step, r.steps, std::string(filled, '='), std::string(width - filled, ' '),
                                         r.loss, last_val_, fps_, duration(eta));
    if (tty_) fmt::print(stderr, "\r{}\x1b[K{}", line, r.step == r.steps ? "\n" : "");
    else if (r.step % log_every_ == 0 || r.val_nll || r.step == r.steps) fmt::print(stderr, "{}\n", line);
  }

 private:
  bool tty_, quiet_;
  int log_every_;
  long first_ = 0;
  double fps_ = 0;
  std::string last_val_ = "-";
};

// A preset is a whole recipe; options given on the command line win over it.
// chor: what measures best on the shared CMU dance (scripts/quality.sh):
// grounded coordinates (root-relative, the lowest foot's height in the
// root's slot: issue 30's feet on the floor), absolute target, a 3x256 LSTM with 8
// components. Augmented clips (--augment) gave a far better validation NLL
// but faster, skating generation, so the preset leaves them out. paper: the paper's exact setup (world
// positions, 3x1024, 20 components, windows of 1024 frames, batches of 512).
void apply_preset(TrainArgs& a, const CLI::App& cmd) {
  auto unset = [&](const char* option) { return cmd.get_option(option)->count() == 0; };
  train::TrainConfig& c = a.config;
  const bool paper = a.preset == "paper";
  if (!paper && a.preset != "chor") throw ParameterError(fmt::format("--preset: '{}' is not chor or paper", a.preset));
  if (unset("--coords")) a.coords = paper ? "world" : "grounded";
  if (unset("--hidden")) c.model.hidden = paper ? 1024 : 256;
  if (unset("--mixtures")) c.model.mixtures = paper ? 20 : 8;
  a.seq_given = !unset("--seq");
  if (unset("--seq")) c.seq = paper ? 1024 : 64;
  if (unset("--batch")) c.batch = paper ? 512 : 16;
}

std::string figure(double v) { return std::isfinite(v) ? fmt::format("{:.4f}", v) : "-"; }

void print_metrics(const train::RunMetrics& m, int seq, const std::string& model) {
  fmt::print("\nvalidation: {} windows of {} frames           NLL/frame   MSE/value (normalized)\n", m.model.windows,
             seq + 1);
  if (!model.empty()) fmt::print("  {:<40} {:>10} {:>10}\n", model, figure(m.model.nll), figure(m.model.mse));
  if (!model.empty() && m.model_on_training.windows > 0)
    fmt::print("  {:<40} {:>10} {:>10}\n", "  the same on training windows", figure(m.model_on_training.nll),
               figure(m.model_on_training.mse));
  fmt::print("  {:<40} {:>10} {:>10}\n", "constant velocity (eq. 7)", "-", figure(m.constant_velocity_mse));
  fmt::print("  {:<40} {:>10} {:>10}\n", "Gaussian on the previous frame", figure(m.previous_frame_nll), "-");
}

// Whether the decoder uses its codes: held-out NLL with each phrase's own, another's and none.
void print_vocabulary_metrics(const train::RunMetrics& m, const std::string& run, const model::VocabularyShape& v) {
  const nlohmann::json j = read_json_file(fs::path(run) / "metrics.json").at("vocabulary");
  auto value = [&](const char* key) { return j.at(key).is_null() ? NAN : j.at(key).get<double>(); };
  fmt::print("\nvalidation: {} phrases of {} frames in {} windows      NLL/frame\n", j.at("phrases").get<long>(),
             v.phrase_frames, m.model.windows);
  fmt::print("  {:<46} {:>10}\n", fmt::format("each phrase's own code (step {})", m.step), figure(value("val_nll")));
  fmt::print("  {:<46} {:>10}\n", "another phrase's code", figure(value("val_nll_shuffled_z")));
  fmt::print("  {:<46} {:>10}\n", "a zero code", figure(value("val_nll_zero_z")));
  fmt::print("  {:<46} {:>10}\n", "the same on training windows", figure(m.model_on_training.nll));
  fmt::print("KL {} nats a phrase; {} of {} latent values active\n", figure(value("val_kl_per_phrase")),
             j.at("active_units").get<int>(), v.latent);
}

// The paper's eq. (7) needs no training: measure it and write its metrics.
void run_constant_velocity(const TrainArgs& a, const Corpus& corpus) {
  const FrameCodec codec(*parse_coordinates(a.coords), corpus.skeleton, a.corpus);
  const train::RunMetrics m = train::baseline_metrics(train::model_frames(corpus, codec), a.config.seq, a.config.val_windows);
  fs::create_directories(a.run);
  nlohmann::json j = train::to_json(m);
  j["model"] = {{"name", "constant-velocity"}, {"val_nll", nullptr},
                {"val_mse", std::isfinite(m.constant_velocity_mse) ? nlohmann::json(m.constant_velocity_mse) : nlohmann::json(nullptr)}};
  write_file_atomic(fs::path(a.run) / "metrics.json", j.dump(1) + "\n");
  print_metrics(m, a.config.seq, "");
}

// What a frame the network reads holds: the corpus's clips in the run's
// coordinates, or with --partner the follower's frames (on one dancer's body)
// and its leader's joints beside them.
void set_frame_widths(const TrainArgs& a, const Corpus& corpus, train::TrainConfig& config) {
  if (!a.partner) {
    auto only_partner = [](bool asked, const char* flag) {
      if (asked) throw ParameterError(fmt::format("{}: is a partner model's setting (--partner)", flag));
    };
    only_partner(a.leader != "a" || a.leader_input != "observed", "--leader");
    only_partner(a.follower_root != "integrated", "--follower-root");
    only_partner(a.follower_velocity != "own", "--follower-velocity");
    config.model.input = FrameCodec(config.coords, corpus.skeleton, a.corpus).width();
    return;
  }
  if (config.coords == Coordinates::Rotations) throw ParameterError(model::kRotationsPartner);
  const model::PartnerRoles& roles = config.partner.emplace(
      model::PartnerRoles{.leader = a.leader == "b" ? 1 : 0, .leader_zeroed = a.leader_input == "zeroed",
                          .root_from_leader = a.follower_root == "leader",
                          .velocity_from_leader = a.follower_velocity == "leader"});
  const Skeleton body = train::partner_body(corpus, a.corpus);
  config.model.input = model::own_width(FrameCodec(config.coords, body, a.corpus), roles.root_from_leader);
  config.model.condition = static_cast<int>(body.size() * 3);
}

// A vocabulary's VAE: phrases of --phrase-seconds at the corpus's rate, windows of 4 phrases unless --seq says.
void set_vocabulary(const TrainArgs& a, const Corpus& corpus, train::TrainConfig& config) {
  if (!(a.phrase_seconds > 0 && a.phrase_seconds <= 60))
    throw ParameterError(fmt::format("--phrase-seconds: {} is not above 0 and at most 60", a.phrase_seconds));
  model::VocabularyShape& v = config.vocabulary.emplace(a.vocab);
  v.phrase_frames = std::max(2, static_cast<int>(std::lround(a.phrase_seconds * corpus.fps)));
  v.bidirectional = !a.unidirectional;
  if (!a.seq_given) config.seq = 4 * v.phrase_frames;
}

// The run's configuration: the flags for a new run (replacing an old one
// with --force), or the run's config.json when resuming. Reads and changes
// the run folder: rank 0 only.
train::TrainConfig resolve_config(const TrainArgs& a, const Corpus& corpus) {
  train::TrainConfig config = a.config;
  if (a.resume) {
    const fs::path cfg = fs::path(a.run) / "config.json";
    if (!fs::exists(cfg)) throw InputError(a.run, 0, "", "not a run to resume (no config.json)");
    config = train::train_config_from_json(read_json_file(cfg).at("train"), cfg.string());
    if (a.steps_given) config.steps = a.config.steps;  // a resumed run may be asked to go further
  } else {
    if (fs::exists(a.run) && !fs::is_empty(a.run)) {
      if (!a.force) throw ParameterError(fmt::format("{} already holds a run (use --resume to continue it, --force to replace it)", a.run));
      fs::remove_all(a.run);
    }
    config.optimizer.kind = train::parse_optimizer(a.optimizer);
    config.model.delta = a.target == "delta";
    config.coords = *parse_coordinates(a.coords);
    config.model.head = a.loss == "mse" ? nn::HeadKind::Mse : nn::HeadKind::Mdn;
    set_frame_widths(a, corpus, config);
    config.augment = parse_augment(a.augment, "--augment");
    config.augment.mirror_map = a.mirror_map;
    if (a.vocabulary) set_vocabulary(a, corpus, config);
  }
  config.validate();
  return config;
}

// Every rank reads the corpus (the same path on every node) and rank 0 the
// run folder; rank 0's configuration is the job's.
void run_train(TrainArgs& a, train::Collective& job) {
  const bool lead = job.rank() == 0;
  Corpus corpus;
  train::TrainConfig config;
  train::on_every_rank(job, [&] {
    corpus = load_corpus(a.corpus);
    if (a.loss == "constant-velocity" && job.size() > 1)
      throw ParameterError("--loss constant-velocity trains nothing: run it without mpirun");
    if (a.loss != "constant-velocity" && lead) config = resolve_config(a, corpus);
  });
  if (a.loss == "constant-velocity") return run_constant_velocity(a, corpus);
  train::require_rank0s_corpus(job, corpus, a.corpus);
  config = train::rank0s_config(job, config);
  const bool can_validate = std::any_of(corpus.clips.begin(), corpus.clips.end(), [&](const CorpusClip& c) {
    return c.split == Split::Validation && c.clip.frames() > static_cast<std::size_t>(config.seq);
  });
  if (!can_validate && lead)
    fmt::print(stderr, "note: no validation clip has {} frames, so nothing is validated and the best checkpoint is the "
                       "last (import with --val-fraction, or train with a shorter --seq)\n",
               config.seq + 1);
  Progress progress(a.quiet, config.log_every);
  if (!a.quiet && lead) {
    fmt::print(stderr, "training {}x{} peephole LSTM + MDN (m {}) on {} ({} training frames), B {} T {}, {}\n",
               config.model.layers, config.model.hidden, config.model.mixtures, a.corpus, corpus.frames(Split::Train),
               config.batch, config.seq, train::to_string(config.optimizer.kind));
    if (config.augment.any())
      fmt::print(stderr, "augmented: {} (copies of the training clips; validation stays real)\n",
                 augment_words(config.augment));
    if (job.size() > 1)
      fmt::print(stderr, "data-parallel: {} ranks, {} windows each of every batch of {} ({}), gradients summed in "
                         "buckets of {} MiB\n",
                 job.size(), train::shard_of(config.batch, 0, job.size()).count, config.batch, job.where(),
                 a.bucket_mb);
  }
  train::DataParallel parallel{&job, static_cast<std::size_t>(a.bucket_mb) << 20};
  const train::RunMetrics m = train::train(corpus, a.corpus, config, a.run, a.resume,
                                           [&](const train::StepReport& r) { progress(r); }, parallel);
  if (!lead) return;
  fmt::print("run {}\n", a.run);
  if (config.vocabulary) return print_vocabulary_metrics(m, a.run, *config.vocabulary);
  print_metrics(m, config.seq,
                fmt::format("this model ({}, step {})", config.model.head == nn::HeadKind::Mdn ? "MDN" : "MSE", m.step));
}

// The network and what it models.
void add_model_options(CLI::App* cmd, TrainArgs& a) {
  train::TrainConfig& c = a.config;
  cmd->add_option("--layers", c.model.layers, "LSTM layers")->capture_default_str();
  cmd->add_option("--hidden", c.model.hidden, "Cells per LSTM layer (preset chor: 256; paper: 1024)");
  cmd->add_option("--mixtures", c.model.mixtures, "MDN components (preset chor: 8; paper: 20)");
  cmd->add_flag("--diagonal-sigma", c.model.diagonal_sigma, "A sigma per component and dimension (default: one per component, as the paper)");
  cmd->add_option("--sigma-min", c.model.sigma_min, "Floor of the MDN widths, in normalized units")->capture_default_str();
  cmd->add_option("--loss", a.loss,
                  "mdn (the paper's model), mse (a plain regression LSTM, Figure 3's baseline) or constant-velocity "
                  "(eq. 7, no training: only measured)")
      ->capture_default_str()
      ->check(CLI::IsMember({"mdn", "mse", "constant-velocity"}));
  cmd->add_option("--target", a.target,
                  "What the MDN models: absolute (the next frame, as the paper) or delta (the motion to it)")
      ->capture_default_str()
      ->check(CLI::IsMember({"absolute", "delta"}));
  cmd->add_option("--coords", a.coords,
                  "What a frame holds: world (joint positions, the paper's), root-relative (the pose relative to "
                  "the root, with the root's height and floor velocity), which cannot drift apart in long generation, "
                  "grounded (root-relative, with the lowest foot's height in place of the root's: the feet stay on "
                  "the floor and the pose sets the root's height), or rotations (each joint's rotation and the root's motion, decoded by forward kinematics), which "
                  "cannot stretch the body either (needs a skeleton with rest offsets: BVH); preset chor: "
                  "grounded, paper: world")
      ->check(CLI::IsMember({"world", "root-relative", "grounded", "rotations"}));
}

// Windows, steps and the optimizer; returns --steps (a resumed run may be given more).
CLI::Option* add_optimization_options(CLI::App* cmd, TrainArgs& a) {
  train::TrainConfig& c = a.config;
  cmd->add_option("--seq", c.seq, "Frames per training window (BPTT length; preset chor: 64, paper: 1024)");
  cmd->add_option("--batch", c.batch, "Windows per step (preset chor: 16, paper: 512)");
  CLI::Option* steps = cmd->add_option("--steps", c.steps, "Training steps in all")->capture_default_str();
  cmd->add_option("--optimizer", a.optimizer, "rmsprop (the paper's) or adam")->capture_default_str()
      ->check(CLI::IsMember({"rmsprop", "adam"}));
  cmd->add_option("--lr", c.optimizer.lr, "Learning rate")->capture_default_str();
  cmd->add_option("--clip", c.optimizer.clip_norm, "Gradient-norm clipping (0: off)")->capture_default_str();
  cmd->add_option("--weight-decay", c.optimizer.weight_decay, "L2 weight decay")->capture_default_str();
  cmd->add_flag("--bf16", c.bf16,
                "Mixed precision: every big product of training in bfloat16 with float32 sums (AVX512_BF16; weights, "
                "optimizer state, cell state and loss stay float32)");
  cmd->add_flag("--tbptt", c.tbptt, "Truncated BPTT: carry the LSTM state across consecutive windows of each clip");
  return steps;
}

// What makes a model hold up in long generation, and fine-tuning.
void add_long_generation_options(CLI::App* cmd, TrainArgs& a) {
  train::TrainConfig& c = a.config;
  cmd->add_option("--input-noise", c.input_noise,
                  "Denoising: noise (std, normalized units) added to the frames the network reads, so it learns to "
                  "pull drifted frames back (long generation); 0: off")
      ->capture_default_str();
  cmd->add_option("--auto-condition", c.auto_condition,
                  "Auto-conditioning: alternate N frames read from the data with N read from the network's own "
                  "samples (long generation); 0: off")
      ->capture_default_str();
  cmd->add_option("--dropout", c.dropout,
                  "Inverted dropout with this probability on the outputs of each LSTM layer below the top one, as "
                  "PyTorch's nn.LSTM(dropout=p) (regularization); training only; 0: off")
      ->capture_default_str();
  cmd->add_option("--augment", a.augment,
                  "Copies of the training clips, comma-separated: mirror (left-right, joints swapped), yaw (each copy "
                  "turned about the vertical), tempo (10 % slower and faster), swap (a couple corpus's dancers "
                  "exchanged: either partner leads); or none")
      ->capture_default_str();
  cmd->add_option("--mirror-map", a.mirror_map,
                  "JSON {\"HandLeft\": \"HandRight\", ...} pairing the joints for --augment mirror (default: from "
                  "their names)");
  cmd->add_option("--init", c.init, "Start from the best weights of this run (fine-tuning; same model and corpus)");
}

// A partner model (issue 16): a couple corpus's follower beside its leader.
void add_partner_options(CLI::App* cmd, TrainArgs& a) {
  cmd->add_flag("--partner", a.partner,
                "A partner model on a corpus of couples (chor import --couples): it dances the follower, reading "
                "the leader's frames, which it never generates");
  cmd->add_option("--leader", a.leader, "With --partner: the dancer who leads, a or b (the couple's first or second)")
      ->capture_default_str()
      ->check(CLI::IsMember({"a", "b"}));
  cmd->add_option("--leader-input", a.leader_input,
                  "With --partner: observed, or zeroed (baseline 1: the model never hears the leader)")
      ->capture_default_str()
      ->check(CLI::IsMember({"observed", "zeroed"}));
  cmd->add_option("--follower-root", a.follower_root,
                  "With --partner: where the follower's floor position comes from: integrated from its own velocity, "
                  "as a solo dancer's, or its offset from the leader's root (leader: it cannot drift away; with "
                  "--leader-input zeroed the offset is from the leader's first position)")
      ->capture_default_str()
      ->check(CLI::IsMember({"integrated", "leader"}));
  cmd->add_option("--follower-velocity", a.follower_velocity,
                  "With --partner: the follower's root velocity is its own, or relative to its leader's (leader: it "
                  "moves with the leader unless it predicts otherwise)")
      ->capture_default_str()
      ->check(CLI::IsMember({"own", "leader"}));
}

// A movement vocabulary (issue 32): a recurrent VAE around the model.
void add_vocabulary_options(CLI::App* cmd, TrainArgs& a) {
  model::VocabularyShape& v = a.vocab;
  cmd->add_flag("--vocabulary", a.vocabulary,
                "A movement vocabulary: a recurrent VAE whose LSTM encoder gives each phrase a latent code and whose "
                "decoder, this LSTM + MDN, dances the phrase from it (config.json kind: vocabulary)");
  cmd->add_option("--phrase-seconds", a.phrase_seconds, "With --vocabulary: a phrase's length")->capture_default_str();
  cmd->add_option("--latent", v.latent, "With --vocabulary: a phrase's code's values")->capture_default_str();
  cmd->add_option("--encoder-hidden", v.encoder_hidden, "With --vocabulary: cells of each encoder direction")
      ->capture_default_str();
  cmd->add_flag("--unidirectional", a.unidirectional, "With --vocabulary: the encoder reads each phrase forwards only");
  cmd->add_option("--beta", v.beta, "With --vocabulary: the KL term's weight")->capture_default_str();
  cmd->add_option("--free-bits", v.free_bits,
                  "With --vocabulary: nats per latent value under which its KL is not pushed down (against "
                  "posterior collapse)")
      ->capture_default_str();
  cmd->add_option("--kl-anneal", v.kl_anneal_steps, "With --vocabulary: steps over which the KL weight rises to --beta")
      ->capture_default_str();
  cmd->add_option("--symbols", v.symbols,
                  "With --vocabulary: symbols learned from the training phrases' codes at the end (k-means)")
      ->capture_default_str();
}

// How often to validate, checkpoint and log; the seed; the data-parallel buckets.
void add_schedule_options(CLI::App* cmd, TrainArgs& a) {
  train::TrainConfig& c = a.config;
  cmd->add_option("--val-every", c.val_every, "Steps between validations")->capture_default_str();
  cmd->add_option("--val-windows", c.val_windows, "Validation windows")->capture_default_str();
  cmd->add_option("--checkpoint-every", c.checkpoint_every, "Steps between checkpoints")->capture_default_str();
  cmd->add_option("--log-every", c.log_every, "Steps between log lines")->capture_default_str();
  cmd->add_option("--seed", c.seed, "Seed of the initial weights and the window sampling")->capture_default_str();
  cmd->add_option("--bucket-mb", a.bucket_mb,
                  "Under mpirun: MiB of gradients per sum over the ranks (summed while the backward pass goes on)")
      ->capture_default_str()
      ->check(CLI::Range(1, 1024));
}

}  // namespace

void add_train_command(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand("train", "Train the chor-rnn model (peephole LSTM + MDN) on a corpus");
  auto a = std::make_shared<TrainArgs>();  // the callback's: it outlives this function
  cmd->add_option("corpus", a->corpus, "Corpus folder (from chor import)")->required();
  cmd->add_option("-o,--output", a->run, "Run folder to write")->required();
  cmd->add_option("--preset", a->preset,
                  "A whole recipe, which the options given beside it override: chor (grounded coordinates, "
                  "3x256, 8 components, windows of 64 x 16: what measures best) or paper (the paper's setup: world "
                  "positions, 3x1024, 20 components, windows of 1024 x 512)")
      ->capture_default_str();
  add_model_options(cmd, *a);
  CLI::Option* steps = add_optimization_options(cmd, *a);
  add_long_generation_options(cmd, *a);
  add_partner_options(cmd, *a);
  add_vocabulary_options(cmd, *a);
  add_schedule_options(cmd, *a);
  cmd->add_flag("--resume", a->resume, "Continue the run in --output from its latest checkpoint");
  cmd->add_flag("--force", a->force, "Replace an existing run");
  cmd->add_flag("-q,--quiet", a->quiet, "No progress output");
  cmd->callback([a, steps, cmd] {
    a->steps_given = steps->count() > 0;
    apply_preset(*a, *cmd);
    // Under mpirun this joins the job (MPI_Init); started alone, MPI is never touched.
    const std::unique_ptr<train::Collective> job = train::join_job();
    if (job->size() == 1) return run_train(*a, *job);
    error_source() = fmt::format("chor ({})", job->where());
    try {
      run_train(*a, *job);
    } catch (...) {
      const bool together = job->failure_agreed;
      const int code = report_error(std::current_exception());
      // Every rank stopped together: each has said its part before any exits
      // (mpirun ends the job at the first failed exit). Otherwise the others
      // may be waiting in a sum: end the job.
      if (!together) job->abort("stopping the job", code);
      job->barrier();
      throw ExitCode{code};
    }
  });
}

}  // namespace chor::cli
