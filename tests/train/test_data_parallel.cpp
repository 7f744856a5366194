// Data-parallel training: shards, the bucketed gradient sums, and whole jobs
// under mpirun on loopback (when built with CHOR_MPI): N ranks with B/N
// windows each train the same weights as one process with B, resume with
// another N, and a rank that dies stops the job with the checkpoint intact.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/errors.hpp"
#include "motion/clip_store.hpp"
#include "motion/corpus.hpp"
#include "motion/import.hpp"
#include "train/collective.hpp"
#include "train/gradient_reducer.hpp"
#include "model/run_folder.hpp"
#include "train/run_folder.hpp"
#include "train/trainer.hpp"
#include "train/windows.hpp"
#include "test_util.hpp"
#include "tiny_run.hpp"

namespace chor::train {
namespace {

namespace fs = std::filesystem;

TEST(DataParallel, ShardsTakeEveryWindowOfTheBatchOnce) {
  for (int batch : {1, 2, 7, 16, 512})
    for (int ranks = 1; ranks <= std::min(batch, 5); ++ranks) {
      int next = 0;
      for (int r = 0; r < ranks; ++r) {
        const Shard s = shard_of(batch, r, ranks);
        EXPECT_EQ(s.first, next) << batch << " " << ranks;
        EXPECT_GE(s.count, batch / ranks);
        EXPECT_LE(s.count, batch / ranks + 1);
        next += s.count;
      }
      EXPECT_EQ(next, batch);
    }
}

// One rank of a pretend job: records what it was asked to sum.
class RecordingCollective : public Collective {
 public:
  struct Sum {
    std::size_t begin, end;
    int ready_calls;  // how many ready_from calls came before it
  };
  std::vector<Sum> sums;
  int ready_calls = 0, waits = 0;
  float* base = nullptr;
  int size() const override { return 2; }
  void start_sum(float* data, std::size_t n) override {
    const auto begin = static_cast<std::size_t>(data - base);
    sums.push_back({begin, begin + n, ready_calls});
  }
  void progress() override { ++ready_calls; }
  void wait() override { ++waits; }
};

TEST(DataParallel, BucketsCoverTheGradientOnceAndStartAsTheBackwardPassFinishesThem) {
  const nn::ModelLayout layout = nn::make_layout({.input = 6, .hidden = 16, .layers = 3, .mixtures = 2});
  std::vector<float> params;
  nn::init_parameters(layout, 3, params);
  const int T = 5, B = 3;
  std::vector<float> x((T + 1) * B * 6);
  std::mt19937 rng(1);
  std::normal_distribution<float> n;
  for (float& v : x) v = n(rng);

  // The gradients without a reducer, and those the hook sees as final.
  nn::ModelWorkspace<float> ws;
  std::vector<float> expected(params.size(), 0.f), grads(params.size(), 0.f);
  nn::model_loss<float>(layout, params.data(), x.data(), T, B, ws, expected.data());

  // When the hook is called, everything from its offset on is final.
  std::vector<std::size_t> offsets;
  const nn::GradientsReady check = [&](std::size_t offset) {
    offsets.push_back(offset);
    for (std::size_t i = offset; i < params.size(); ++i) ASSERT_EQ(grads[i], expected[i]) << "not final at " << i;
  };
  nn::model_loss<float>(layout, params.data(), x.data(), T, B, ws, grads.data(), nullptr, nullptr, nullptr, check);

  RecordingCollective comm;
  comm.base = grads.data();
  const std::size_t bucket = layout.parameters / 7 + 1;
  GradientReducer reducer(comm, params.size(), bucket, 0.25);
  const nn::GradientsReady ready = [&](std::size_t offset) { reducer.ready_from(offset); };
  std::fill(grads.begin(), grads.end(), 0.f);
  reducer.begin(grads.data());
  nn::model_loss<float>(layout, params.data(), x.data(), T, B, ws, grads.data(), nullptr, nullptr, nullptr, ready);
  reducer.finish();

  // Head first, then the layers from the top.
  ASSERT_EQ(offsets.size(), 4u);
  EXPECT_EQ(offsets[0], layout.head_offset());
  for (int l = 2; l >= 0; --l) EXPECT_EQ(offsets[3 - l], layout.lstm_offset(l));
  // Buckets from the end, each summed once, and each started as soon as it was final.
  ASSERT_EQ(comm.sums.size(), reducer.buckets());
  std::size_t end = params.size();
  for (const auto& s : comm.sums) {
    EXPECT_EQ(s.end, end);
    EXPECT_LE(s.end - s.begin, bucket);
    end = s.begin;
    int final_after = 0;  // the ready call after which all of it was final
    while (final_after < 4 && offsets[static_cast<std::size_t>(final_after)] > s.begin) ++final_after;
    EXPECT_EQ(s.ready_calls, final_after < 4 ? final_after : 4) << "bucket at " << s.begin;
  }
  EXPECT_EQ(end, 0u);
  EXPECT_LT(comm.sums.front().ready_calls, 4) << "no bucket was started before the backward pass ended";
  EXPECT_EQ(comm.waits, 1);
  // Each value weighted by this rank's share (the pretend sum adds nothing).
  for (std::size_t i = 0; i < grads.size(); ++i) ASSERT_FLOAT_EQ(grads[i], 0.25f * expected[i]);
}

TEST(DataParallel, ShardedSamplingDrawsTheSameBatchAsOneProcess) {
  Sequences seqs;
  seqs.dims = 2;
  for (int c = 0; c < 3; ++c) {
    std::vector<float> f(2 * (40 + 10 * c));
    for (std::size_t i = 0; i < f.size(); ++i) f[i] = static_cast<float>(c * 1000 + i);
    seqs.frames.push_back(f);
    seqs.names.push_back("c");
  }
  const int B = 7, window = 9;
  for (bool sequential : {false, true}) {
    WindowSampler whole(seqs, window, 5);
    std::vector<WindowSampler> ranks;
    for (int r = 0; r < 3; ++r) ranks.emplace_back(seqs, window, 5);
    for (int step = 0; step < 12; ++step) {
      std::vector<float> all, part;
      std::vector<bool> restarted_all, restarted;
      if (sequential) whole.sample_sequential(B, all, restarted_all);
      else whole.sample(B, all);
      for (int r = 0; r < 3; ++r) {
        const Shard s = shard_of(B, r, 3);
        if (sequential) ranks[r].sample_sequential(B, part, restarted, s);
        else ranks[r].sample(B, part, s);
        ASSERT_EQ(part.size(), static_cast<std::size_t>(window * s.count * 2));
        for (int t = 0; t < window; ++t)
          for (int b = 0; b < s.count; ++b)
            for (int d = 0; d < 2; ++d)
              ASSERT_EQ(part[(t * s.count + b) * 2 + d], all[(t * B + s.first + b) * 2 + d]) << step << " " << r;
        if (sequential) {
          for (int b = 0; b < s.count; ++b) EXPECT_EQ(restarted[b], restarted_all[s.first + b]);
        }
        EXPECT_EQ(ranks[r].rng_state(), whole.rng_state());
      }
    }
  }
}

TEST(DataParallel, StartedAloneChorIsOneProcessWithoutMpi) {
  ASSERT_FALSE(launched_by_launcher()) << "the tests must not run under mpirun";
  const auto job = join_job();
  EXPECT_EQ(job->size(), 1);
  EXPECT_EQ(job->rank(), 0);
  EXPECT_EQ(job->where(), "rank 0 of 1");
  if (!built_with_mpi()) {
    setenv("OMPI_COMM_WORLD_SIZE", "2", 1);
    EXPECT_THROW(join_job(), ParameterError);
    unsetenv("OMPI_COMM_WORLD_SIZE");
  }
}

TEST(DataParallel, BatchSmallerThanTheJobIsRefused) {
  // Checked before any file is touched; a job of 4 ranks modelled by a collective that says so.
  class FourRanks : public Collective {
    int size() const override { return 4; }
  } four;
  test::TempDir tmp;
  std::vector<Clip> clips = {import_clip(test::salsa("01.bvh"), test::salsa_options())};
  const Corpus corpus = build_corpus(std::move(clips), {.val_fraction = 0.2, .mode = "chunks", .seed = 1}, "kinect25");
  TrainConfig c;
  c.model = test::tiny_model();
  c.seq = 16;
  c.batch = 3;
  try {
    train(corpus, "corpus", c, tmp.path / "run", false, [](const StepReport&) {}, {&four});
    FAIL() << "no error";
  } catch (const ParameterError& e) {
    EXPECT_NE(std::string(e.what()).find("--batch 3"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(tmp.path / "run"));
}

#ifdef CHOR_MPIEXEC

// mpirun with N ranks of chor (loopback; root needs OpenMPI's consent).
std::string mpirun(int ranks) {
  return fmt::format("{} -np {} --oversubscribe {} ", CHOR_MPIEXEC, ranks, geteuid() == 0 ? "--allow-run-as-root" : "");
}

// Salsa takes as a corpus folder, for the chor program.
struct CorpusFolder {
  test::TempDir tmp;
  fs::path path = tmp.path / "corpus";
  explicit CorpusFolder(const std::vector<std::string>& takes = {"01.bvh", "02.bvh"}) {
    std::vector<Clip> clips;
    for (const std::string& take : takes) clips.push_back(import_clip(test::salsa(take), test::salsa_options()));
    save_corpus(build_corpus(std::move(clips), {.val_fraction = 0.2, .mode = "chunks", .seed = 1}, "kinect25"), path,
                false);
  }
};

std::string train_args(const fs::path& corpus, const fs::path& run, const std::string& more) {
  return fmt::format("train {} -o {} --hidden 32 --layers 2 --mixtures 3 --seq 16 --val-every 3 --checkpoint-every 3 "
                     "--log-every 1 -q {}",
                     corpus.string(), run.string(), more);
}

std::vector<nlohmann::json> log_lines(const fs::path& run) {
  std::ifstream in(run / "log.jsonl");
  std::vector<nlohmann::json> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(nlohmann::json::parse(line));
  return lines;
}

// The same training, to float tolerance: every step's loss and gradient norm
// (which would show a batch summed instead of averaged), and the weights
// (which would show ranks reading the same windows, or others than one process's).
void expect_same_training(const fs::path& one, const fs::path& job) {
  const auto a = log_lines(one), b = log_lines(job);
  ASSERT_EQ(a.size(), b.size());
  ASSERT_FALSE(a.empty());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i]["step"], b[i]["step"]);
    EXPECT_NEAR(b[i]["loss"].get<double>(), a[i]["loss"].get<double>(), 1e-5 * std::abs(a[i]["loss"].get<double>()));
    EXPECT_NEAR(b[i]["grad_norm"].get<double>(), a[i]["grad_norm"].get<double>(), 1e-4 * a[i]["grad_norm"].get<double>());
    if (a[i].contains("val_nll")) {
      EXPECT_NEAR(b[i]["val_nll"].get<double>(), a[i]["val_nll"].get<double>(), 1e-3);
    }
  }
  const model::LoadedModel wa = model::load_model(one, "latest"), wb = model::load_model(job, "latest");
  ASSERT_EQ(wa.step, wb.step);
  std::vector<float> init;
  nn::init_parameters(wa.layout, 1, init);
  double diff = 0, moved = 0;
  for (std::size_t i = 0; i < wa.params.size(); ++i) {
    diff = std::max(diff, static_cast<double>(std::abs(wa.params[i] - wb.params[i])));
    moved = std::max(moved, static_cast<double>(std::abs(wa.params[i] - init[i])));
  }
  EXPECT_LT(diff, 5e-5) << "weights differ by " << diff;
  EXPECT_GT(moved, 100 * diff) << "training moved the weights by only " << moved;
}

TEST(DataParallel, TwoRanksWithHalfTheBatchEachTrainTheSameWeightsAsOneProcess) {
  CorpusFolder corpus;
  const fs::path one = corpus.tmp.path / "one", two = corpus.tmp.path / "two";
  ASSERT_EQ(test::run_chor(train_args(corpus.path, one, "--batch 8 --steps 6")).exit_code, 0);
  const auto r = test::run_shell(mpirun(2) + CHOR_BINARY + " " + train_args(corpus.path, two, "--batch 8 --steps 6"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  expect_same_training(one, two);
  EXPECT_EQ(log_lines(two).front()["ranks"], 2);
  EXPECT_GE(log_lines(two).front()["exchange_wait_s"].get<double>(), 0.0);
  // A one-process run resumed by two ranks: the same again.
  const fs::path later = corpus.tmp.path / "later";
  ASSERT_EQ(test::run_chor(train_args(corpus.path, later, "--batch 8 --steps 3")).exit_code, 0);
  const auto resumed = test::run_shell(mpirun(2) + CHOR_BINARY +
                                 fmt::format(" train {} -o {} --resume --steps 6 -q", corpus.path.string(), later.string()));
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  expect_same_training(one, later);
  // Rank 0 alone wrote the run, and the metrics are the job's.
  const auto m1 = read_json_file(one / "metrics.json"), m2 = read_json_file(two / "metrics.json");
  EXPECT_NEAR(m2["model"]["val_nll"].get<double>(), m1["model"]["val_nll"].get<double>(), 1e-3);
}

// A vocabulary's VAE (issue 32) shards as chor-rnn does: each window's sampling
// noise is drawn from its index in the batch, whichever rank holds it. (Free
// bits are over each rank's share, so this job trains without them.)
TEST(DataParallel, AVocabularyShardsToo) {
  CorpusFolder corpus;
  const fs::path one = corpus.tmp.path / "one", two = corpus.tmp.path / "two";
  const std::string vocabulary = "--batch 6 --steps 6 --vocabulary --phrase-seconds 0.25 --latent 3 --encoder-hidden 8 "
                                 "--free-bits 0 --kl-anneal 3";
  ASSERT_EQ(test::run_chor(train_args(corpus.path, one, vocabulary)).exit_code, 0);
  const auto r = test::run_shell(mpirun(2) + CHOR_BINARY + " " + train_args(corpus.path, two, vocabulary));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  expect_same_training(one, two);
  const auto m1 = read_json_file(one / "metrics.json"), m2 = read_json_file(two / "metrics.json");
  EXPECT_EQ(m2["vocabulary"]["phrases"], m1["vocabulary"]["phrases"]);
  EXPECT_NEAR(m2["vocabulary"]["val_nll_zero_z"].get<double>(), m1["vocabulary"]["val_nll_zero_z"].get<double>(), 1e-3);
}

TEST(DataParallel, TruncatedBpttNoiseAndDropoutShardToo_AndAResumeMayChangeTheRanks) {
  CorpusFolder corpus;
  const fs::path one = corpus.tmp.path / "one", three = corpus.tmp.path / "three";
  // Uneven shares (7 windows over 3 ranks), lanes carrying state, noise drawn
  // for the whole batch, dropout masks drawn per lane.
  const std::string more = "--batch 7 --tbptt --input-noise 0.1 --dropout 0.2";
  ASSERT_EQ(test::run_chor(train_args(corpus.path, one, more + " --steps 6")).exit_code, 0);
  auto r = test::run_shell(mpirun(3) + CHOR_BINARY + " " + train_args(corpus.path, three, more + " --steps 3"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // The checkpoint holds every lane's state, so one process continues the three ranks' run.
  r = test::run_chor(fmt::format("train {} -o {} --resume --steps 6 -q", corpus.path.string(), three.string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  expect_same_training(one, three);
}

TEST(DataParallel, AnErrorEveryRankMeetsIsReportedOnce_OneOnlySomeMeetByThem) {
  CorpusFolder corpus;
  auto r = test::run_shell(mpirun(2) + CHOR_BINARY + " " +
                     train_args(corpus.path, corpus.tmp.path / "run", "--batch 8 --lr -1"));
  EXPECT_NE(r.exit_code, 0);
  const std::string lr = "--lr";
  std::size_t count = 0;
  for (std::size_t at = r.output.find("error: " + lr); at != std::string::npos; at = r.output.find("error: " + lr, at + 1))
    ++count;
  EXPECT_EQ(count, 1u) << r.output;

  // Rank 1 reads another corpus (mpirun's MPMD form): it says so, naming itself.
  CorpusFolder other({"01.bvh", "03.bvh"});
  const std::string args = train_args(corpus.path, corpus.tmp.path / "run2", "--batch 8 --steps 2");
  std::string rank1 = args;
  rank1.replace(rank1.find(corpus.path.string()), corpus.path.string().size(), other.path.string());
  r = test::run_shell(fmt::format("{} -np 1 --oversubscribe {} {} {} : -np 1 {} {}", CHOR_MPIEXEC,
                            geteuid() == 0 ? "--allow-run-as-root" : "", CHOR_BINARY, args, CHOR_BINARY, rank1));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("rank 1 of 2"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(other.path.string() + ": differs from rank 0's"), std::string::npos) << r.output;
}

TEST(DataParallel, VerbsThatDoNotScaleOutRefuseMpirun) {
  const auto r = test::run_shell(mpirun(2) + CHOR_BINARY + " info " + test::salsa("01.bvh"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("chor info runs as one process: start it without mpirun"), std::string::npos) << r.output;
}

// The pids of a process's children and the rank each was given.
std::map<int, pid_t> ranks_of(pid_t launcher) {
  std::map<int, pid_t> ranks;
  for (const auto& e : fs::directory_iterator("/proc")) {
    const std::string name = e.path().filename();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream stat(e.path() / "stat");
    std::string line;
    std::getline(stat, line);
    const auto close = line.rfind(')');
    if (close == std::string::npos) continue;
    std::istringstream rest(line.substr(close + 2));
    char state;
    pid_t parent = 0;
    rest >> state >> parent;
    if (parent != launcher) continue;
    std::ifstream env(e.path() / "environ");
    for (std::string var; std::getline(env, var, '\0');)
      if (var.rfind("OMPI_COMM_WORLD_RANK=", 0) == 0) ranks[std::stoi(var.substr(21))] = std::stoi(name);
  }
  return ranks;
}

TEST(DataParallel, ARankThatDiesStopsTheJobWithAClearErrorAndTheCheckpointStaysValid) {
  CorpusFolder corpus;
  const fs::path run = corpus.tmp.path / "run", out = corpus.tmp.path / "out.txt";
  const std::string cmd = "exec " + mpirun(2) + CHOR_BINARY + " " +
                          train_args(corpus.path, run, "--batch 8 --steps 100000000") + " > " + out.string() + " 2>&1";
  const pid_t launcher = fork();
  ASSERT_GE(launcher, 0);
  if (launcher == 0) {
    execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  const auto waited = [&](auto done) {
    for (int i = 0; i < 600; ++i, std::this_thread::sleep_for(std::chrono::milliseconds(50)))
      if (done()) return true;
    return false;
  };
  ASSERT_TRUE(waited([&] { return fs::exists(run / "checkpoints" / "latest" / "state.json"); }));
  std::map<int, pid_t> ranks;
  ASSERT_TRUE(waited([&] { return (ranks = ranks_of(launcher)).count(1) > 0; }));
  kill(ranks[1], SIGKILL);
  int status = 0;
  ASSERT_TRUE(waited([&] { return waitpid(launcher, &status, WNOHANG) == launcher; })) << "the job did not stop";
  EXPECT_FALSE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  std::ifstream in(out);
  const std::string output((std::istreambuf_iterator<char>(in)), {});
  // mpirun names the rank that died; rank 0 says where the last checkpoint is.
  EXPECT_NE(output.find("rank 1"), std::string::npos) << output;
  EXPECT_NE(output.find("stopped by the launcher"), std::string::npos) << output;
  EXPECT_NE(output.find("--resume -o " + run.string()), std::string::npos) << output;

  // The checkpoint loads, and one process resumes from it.
  const model::LoadedModel latest = model::load_model(run, "latest");
  EXPECT_GT(latest.step, 0);
  const auto r = test::run_chor(
      fmt::format("train {} -o {} --resume --steps {} -q", corpus.path.string(), run.string(), latest.step + 3));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(model::load_model(run, "latest").step, latest.step + 3);
  EXPECT_EQ(log_lines(run).back()["step"], latest.step + 3);
}

#endif  // CHOR_MPIEXEC

}  // namespace
}  // namespace chor::train
