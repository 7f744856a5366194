// chor bench: training and generation speed of the numeric core, in the
// reference's configurations, so that runs compare as ratios against
// ../shared/bench/peer_pytorch.py measured on the same machine (scripts/bench.sh).
#include <immintrin.h>
#include <omp.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <functional>
#include <optional>
#include <cstdio>
#include <numeric>
#include <thread>
#include <random>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "common/errors.hpp"
#include "nn/blas.hpp"
#include "nn/gemm_bf16.hpp"
#include "nn/lstm_kernels.hpp"
#include "nn/model.hpp"
#include "nn/packed_model.hpp"
#include "train/collective.hpp"
#include "train/gradient_reducer.hpp"
#include "train/optimizer.hpp"
#include "train/step.hpp"
#include "train/vocabulary_objective.hpp"
#include "train/windows.hpp"

namespace chor::cli {

namespace {

struct BenchConfig {
  const char* name;
  int layers, hidden, mixtures, batch, seq;
};

// The reference's sizes (../shared/bench/README.md).
constexpr BenchConfig kConfigs[] = {{"S", 3, 256, 8, 32, 128}, {"M", 3, 512, 16, 32, 128}, {"P", 3, 1024, 20, 16, 64}};

struct BenchArgs {
  std::string config = "all", mode = "all";
  int batch = 0;           // training: windows per step (0: the config's)
  int bucket_mb = 4;       // data-parallel training: MiB of gradients per sum
  bool no_overlap = false;  // data-parallel training: sum after the backward pass, not during it
  int repeats = 0;  // 0: by size
  std::vector<int> streams = {1, 16};  // generation
  bool bf16 = false;                    // bfloat16 products: generation's, and training's (issue 35)
  bool vocabulary = false;              // training: a vocabulary's VAE around the model (issue 32)
  bool json = false;
};

using Clock = std::chrono::steady_clock;

double peak_rss_mb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// Multiply-adds x2 of one forward pass over `rows` frames.
double forward_flops(const nn::ModelLayout& L, double rows) {
  double f = 0;
  for (const nn::LstmShape& s : L.lstm) f += 2.0 * rows * (s.input + s.hidden) * 4.0 * s.hidden;
  return f + 2.0 * rows * L.config.hidden * L.head.outputs();
}

std::vector<float> smooth_frames(std::size_t frames, int streams, int dims, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0, 6.28);
  std::vector<float> x(frames * streams * dims);
  for (std::size_t i = 0; i < x.size(); ++i) {
    const std::size_t t = i / (static_cast<std::size_t>(streams) * dims);
    x[i] = static_cast<float>(std::sin(0.05 * static_cast<double>(t) + u(rng)));
  }
  return x;
}

nlohmann::json report(const BenchConfig& c, const char* mode, int batch, int seq, double fps, double gflops) {
  return {{"config", c.name}, {"mode", mode}, {"layers", c.layers}, {"hidden", c.hidden}, {"mixtures", c.mixtures},
          {"batch", batch}, {"seq", seq}, {"frames_per_s", fps}, {"gflops", gflops}, {"peak_rss_mb", peak_rss_mb()}};
}

// What a timed training step moves: the model, or a vocabulary's VAE around it
// (phrases of 32 frames, codes of 32, a 256-cell encoder each way), and the
// multiply-adds x2 of its forward pass a frame.
struct BenchNetwork {
  nn::ModelLayout layout;
  std::vector<float> params;
  std::optional<train::VocabularyObjective> vocabulary;
  double flops_per_row = 0;
};

void make_bench_network(const BenchConfig& c, bool vocabulary, BenchNetwork& n) {
  train::TrainConfig config;
  config.model = {.input = 75, .hidden = c.hidden, .layers = c.layers, .mixtures = c.mixtures};
  config.seq = c.seq;
  if (!vocabulary) {
    n.layout = nn::make_layout(config.model);
    nn::init_parameters(n.layout, 1, n.params);
    n.flops_per_row = forward_flops(n.layout, 1);
    return;
  }
  config.vocabulary = model::VocabularyShape{.phrase_frames = 32};
  const train::VocabularyObjective& v = n.vocabulary.emplace(config, 30.0);
  n.layout = v.layout().whole;
  nn::init_vae_parameters(v.layout(), 1, n.params);
  const nn::LstmShape& e = v.layout().encoder;
  n.flops_per_row = forward_flops(v.layout().decoder, 1) +
                    v.layout().config.directions() * 2.0 * (e.input + e.hidden) * 4.0 * e.hidden;
}

// Complete training steps: forward, backward, clipping and the RMSProp update.
// In a job of several ranks (mpirun) each rank takes its shard of the batch
// and the gradients are summed over the ranks as in chor train: in buckets
// during the backward pass, or with `overlap` off all after it.
nlohmann::json bench_train(const BenchConfig& c, int repeats, train::Collective& job, const BenchArgs& a) {
  BenchNetwork n;
  make_bench_network(c, a.vocabulary, n);
  const nn::ModelLayout& L = n.layout;
  std::vector<float>& params = n.params;
  std::vector<float> grads(L.parameters);
  const int batch = a.batch > 0 ? a.batch : c.batch;
  const train::Shard shard = train::shard_of(batch, job.rank(), job.size());
  std::mt19937_64 rng(2 + static_cast<std::uint64_t>(job.rank()));
  const std::vector<float> x = smooth_frames(c.seq + 1, shard.count, 75, rng);
  nn::ModelWorkspace<float> ws;
  if (a.bf16 && a.vocabulary) throw ParameterError("--bf16: a vocabulary's training is float32 (not with --vocabulary)");
  if (a.bf16 && !nn::bf16_training_available(L.config)) throw ParameterError(nn::bf16_training_refusal(L.config));
  ws.bf16 = a.bf16;
  train::GradientReducer reducer(job, L.parameters, static_cast<std::size_t>(a.bucket_mb) << 18,
                                 static_cast<double>(shard.count) / batch);
  const bool parallel = job.size() > 1;
  nn::GradientsReady ready;
  if (parallel && !a.no_overlap) ready = [&](std::size_t offset) { reducer.ready_from(offset); };
  train::OptimizerConfig oc;
  train::OptimizerState os;
  std::vector<double> times, waits;
  train::StepState state{L, params, grads, os, ws};
  long step_number = 0;
  const std::function<double(const float*, float*)> objective = [&](const float* p, float* g) {
    return n.vocabulary->loss(p, x.data(), shard, ++step_number, g).loss;
  };
  const train::StepInput in{x.data(), c.seq, shard.count, static_cast<double>(shard.count) / batch, nullptr, nullptr,
                            nullptr, n.vocabulary ? &objective : nullptr};
  for (int i = 0; i < repeats + 2; ++i) {  // two warm-up steps size every buffer
    job.barrier();
    const auto t0 = Clock::now();
    const train::StepResult step = train::training_step(state, oc, in, job, reducer, ready);  // chor train's step
    if (i >= 2) {
      times.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
      waits.push_back(step.exchange_s);
    }
  }
  const double t = median(times), rows = static_cast<double>(batch) * c.seq;
  nlohmann::json r = report(c, a.vocabulary ? "train-vocab" : a.bf16 ? "train-bf16" : "train", batch, c.seq, rows / t,
                            3 * n.flops_per_row * rows / t / 1e9);
  if (!parallel) return r;
  // The exchange alone: one blocking sum of the whole gradient.
  std::vector<double> sums;
  for (int i = 0; i < 5; ++i) {
    job.barrier();
    const auto s0 = Clock::now();
    job.start_sum(grads.data(), grads.size());
    job.wait();
    sums.push_back(std::chrono::duration<double>(Clock::now() - s0).count());
  }
  r["ranks"] = job.size();
  r["threads_per_rank"] = omp_get_max_threads();
  r["batch_per_rank"] = shard.count;
  r["overlap"] = !a.no_overlap;
  r["buckets"] = reducer.buckets();
  r["bytes_per_step"] = reducer.bytes_per_step();  // each rank's gradient into the sum (and the sum back)
  r["exchange_wait_ms"] = median(waits) * 1e3;     // after the backward pass, until the sums are in
  r["allreduce_ms"] = median(sums) * 1e3;          // the whole gradient summed once, nothing else running
  return r;
}

// How fast this machine reads `bytes` again and again (GB/s): every core
// summing its part of a buffer of that size, 20 passes. A
// generation step reads every weight once, so for a buffer the size of the
// weights this is the bound on single-stream generation, caches included.
// Measured in a child process so that its buffer stays out of this process's
// peak memory.
// Sums n floats (n a multiple of 128) with eight independent AVX-512 chains,
// so that only the memory system limits it.
__attribute__((target("avx512f"))) float sum_avx512(const float* p, std::size_t n) {
  __m512 acc[8];
  for (__m512& a : acc) a = _mm512_setzero_ps();
  for (std::size_t j = 0; j < n; j += 128)
    for (int k = 0; k < 8; ++k) acc[k] = _mm512_add_ps(acc[k], _mm512_loadu_ps(p + j + 16 * k));
  for (int k = 1; k < 8; ++k) acc[0] = _mm512_add_ps(acc[0], acc[k]);
  float lanes[16];
  _mm512_storeu_ps(lanes, acc[0]);
  return std::accumulate(lanes, lanes + 16, 0.0f);
}

float sum_portable(const float* p, std::size_t n) {
  float lanes[16] = {};
  for (std::size_t j = 0; j < n; j += 16)
    for (int l = 0; l < 16; ++l) lanes[l] += p[j + l];
  return std::accumulate(lanes, lanes + 16, 0.0f);
}

double measure_read_bandwidth(std::size_t bytes, int threads) {
  constexpr int kPasses = 20;
  const std::size_t part = std::max<std::size_t>(bytes / sizeof(float) / threads / 128, 1) * 128;
  std::vector<float> buffer(part * threads, 1.0f);
  const bool avx512 = __builtin_cpu_supports("avx512f");
  std::vector<double> sums(threads);
  std::atomic<int> ready{0};
  std::vector<std::thread> pool;
  Clock::time_point t0;
  for (int k = 0; k < threads; ++k)
    pool.emplace_back([&, k] {
      const float* p = buffer.data() + k * part;
      if (ready.fetch_add(1) + 1 == threads) t0 = Clock::now();
      while (ready.load() < threads) {
      }
      for (int pass = 0; pass < kPasses; ++pass) sums[k] += avx512 ? sum_avx512(p, part) : sum_portable(p, part);
    });
  for (std::thread& t : pool) t.join();
  const double t = std::chrono::duration<double>(Clock::now() - t0).count();
  const double total = std::accumulate(sums.begin(), sums.end(), 0.0);
  return total > 0 ? static_cast<double>(buffer.size()) * sizeof(float) * kPasses / t / 1e9 : 0.0;
}

double read_bandwidth_gbs(std::size_t bytes) {
  const int threads = std::max(1, std::min<int>(omp_get_max_threads(), std::thread::hardware_concurrency()));
  int fds[2];
  if (pipe(fds) != 0) return 0.0;
  const pid_t child = fork();
  if (child == 0) {
    const double gbs = measure_read_bandwidth(bytes, threads);
    const ssize_t written = write(fds[1], &gbs, sizeof gbs);
    _exit(written == sizeof gbs ? 0 : 1);
  }
  close(fds[1]);
  double gbs = 0;
  if (child < 0 || read(fds[0], &gbs, sizeof gbs) != sizeof gbs) gbs = 0;
  close(fds[0]);
  if (child > 0) waitpid(child, nullptr, 0);
  return gbs;
}

constexpr int kGenerationRuns = 5;

// Autoregressive generation: each step runs the network one frame, samples
// the MDN for every stream and feeds the samples back.
nlohmann::json bench_generate(const BenchConfig& c, int streams, int frames, bool bf16) {
  const nn::ModelLayout L = nn::make_layout({.input = 75, .hidden = c.hidden, .layers = c.layers, .mixtures = c.mixtures});
  std::vector<float> params;
  nn::init_parameters(L, 1, params);
  std::mt19937_64 rng(3);
  std::vector<float> x = smooth_frames(1, streams, 75, rng);
  const nn::PackedModel packed(L, params.data(), bf16 ? nn::Precision::BFloat16 : nn::Precision::Float32);
  nn::ModelWorkspace<float> ws;
  nn::RecurrentState<float> state;
  const int out = L.head.outputs();
  auto step = [&] {
    nn::model_forward(packed, x.data(), 1, streams, ws, &state);
    for (int b = 0; b < streams; ++b) nn::sample_frame(L.head, ws.z.data() + b * out, {}, rng, x.data() + b * 75);
  };
  for (int i = 0; i < 5; ++i) step();
  // The median of timed runs of `frames` frames each, as the reference times
  // its generation: one run alone moves with every hiccup of a shared machine.
  std::vector<double> runs;
  for (int run = 0; run < kGenerationRuns; ++run) {
    const auto t0 = Clock::now();
    for (int i = 0; i < frames; ++i) step();
    runs.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
  }
  const double t = median(runs);
  const std::string mode = streams == 1 ? "generate" : fmt::format("generate{}", streams);
  nlohmann::json r = report(c, mode.c_str(), streams, 1, frames * streams / t,
                            forward_flops(L, static_cast<double>(frames) * streams) / t / 1e9);
  // Each step reads every weight once: the bound that reading them sets.
  const double weight_mb = static_cast<double>(L.parameters) * sizeof(float) / 1e6;
  const double gbs = read_bandwidth_gbs(L.parameters * sizeof(float));
  const double bound = gbs * 1e3 / weight_mb * streams;
  r["weight_mb"] = weight_mb;
  r["read_bandwidth_gbs"] = gbs;
  r["read_bound_frames_per_s"] = bound;
  r["of_read_bound"] = frames * streams / t / bound;
  r["timed_runs"] = kGenerationRuns;
  r["frames_per_run"] = frames;
  r["precision"] = nn::precision_name(packed.precision());
  return r;
}

// A 2048^3 product: the float32 peak the training figures are read against, or the bfloat16 one.
nlohmann::json bench_gemm(bool bf16) {
  const int n = 2048;
  std::vector<float> a(static_cast<std::size_t>(n) * n, 0.5f), b(a), c(a.size());
  const auto product = [&] {
    if (bf16) nn::gemm_bf16(false, false, n, n, n, 1.f, a.data(), n, b.data(), n, 0.f, c.data(), n);
    else nn::gemm(false, false, n, n, n, 1.f, a.data(), n, b.data(), n, 0.f, c.data(), n);
  };
  product();
  std::vector<double> times;
  for (int i = 0; i < 5; ++i) {
    const auto t0 = Clock::now();
    product();
    times.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
  }
  return {{"config", "gemm2048"}, {"mode", bf16 ? "gemm-bf16" : "gemm"}, {"frames_per_s", nullptr},
          {"gflops", 2.0 * n * n * n / median(times) / 1e9}, {"peak_rss_mb", peak_rss_mb()}};
}

void print_row(const nlohmann::json& r, bool json) {
  if (json) {
    fmt::print("{}\n", r.dump());
  } else if (r["frames_per_s"].is_null()) {
    fmt::print("  {:<10} {:<11} {:>12} {:>9.1f} {:>9.0f}\n", r["config"].get<std::string>(), r["mode"].get<std::string>(), "-",
               r["gflops"].get<double>(), r["peak_rss_mb"].get<double>());
  } else {
    fmt::print("  {:<10} {:<11} {:>12.0f} {:>9.1f} {:>9.0f}\n",
               fmt::format("{} {}x{}", r["config"].get<std::string>(), r["layers"].get<int>(), r["hidden"].get<int>()),
               r["mode"].get<std::string>(), r["frames_per_s"].get<double>(), r["gflops"].get<double>(),
               r["peak_rss_mb"].get<double>());
  }
  std::fflush(stdout);
}

void run_bench(const BenchArgs& a, train::Collective& job) {
  if (a.vocabulary && a.mode != "train")
    throw ParameterError("--vocabulary: measures a vocabulary's training steps: give --mode train");
  if (job.size() > 1) {
    // Under mpirun: data-parallel training steps only; rank 0 reports.
    if (a.mode != "train") throw ParameterError("--mode: under mpirun only train is measured (data-parallel steps)");
    for (const BenchConfig& c : kConfigs) {
      if (a.config != "all" && a.config != c.name) continue;
      const int big = c.hidden >= 1024 ? 1 : c.hidden >= 512 ? 2 : 4;
      const nlohmann::json r = bench_train(c, a.repeats ? a.repeats : 2 + 8 / big, job, a);
      if (job.rank() != 0) continue;
      if (a.json) {
        fmt::print("{}\n", r.dump());
      } else {
        fmt::print("{} {}x{} train, {} ranks x {} threads, B {} ({} a rank): {:.0f} frames/s, {:.1f} MB summed a step "
                   "in {} buckets, {:.1f} ms waiting for the sums after the backward pass (one sum alone: {:.1f} ms)\n",
                   c.name, c.layers, c.hidden, r["ranks"].get<int>(), r["threads_per_rank"].get<int>(),
                   r["batch"].get<int>(), r["batch_per_rank"].get<int>(), r["frames_per_s"].get<double>(),
                   r["bytes_per_step"].get<double>() / 1e6, r["buckets"].get<int>(), r["exchange_wait_ms"].get<double>(),
                   r["allreduce_ms"].get<double>());
      }
      std::fflush(stdout);
    }
    return;
  }
  if (!a.json) fmt::print("  {:<10} {:<11} {:>12} {:>9} {:>9}\n", "config", "mode", "frames/s", "GFLOP/s", "peak MB");
  if (a.mode == "all" || a.mode == "gemm") {
    print_row(bench_gemm(false), a.json);
    if (nn::gemm_bf16_available()) print_row(bench_gemm(true), a.json);  // the peak bf16 training is read against
  }
  for (const BenchConfig& c : kConfigs) {
    if (a.config != "all" && a.config != c.name) continue;
    const int big = c.hidden >= 1024 ? 1 : c.hidden >= 512 ? 2 : 4;
    if (a.mode == "all" || a.mode == "train")
      print_row(bench_train(c, a.repeats ? a.repeats : 2 + 8 / big, job, a), a.json);
    if (a.mode == "all" || a.mode == "generate") {
      for (int s : a.streams)
        print_row(bench_generate(c, s, a.repeats ? a.repeats * (s == 1 ? 10 : 4) : (s == 1 ? 400 : 100) / big, a.bf16), a.json);
    }
  }
}

}  // namespace

void add_bench_command(CLI::App& app) {
  auto a = std::make_shared<BenchArgs>();
  CLI::App* cmd = app.add_subcommand("bench", "Measure training and generation speed (frames/s, GFLOP/s, peak memory)");
  cmd->add_option("--config", a->config, "S (3x256), M (3x512), P (3x1024, the paper's) or all")
      ->capture_default_str()
      ->check(CLI::IsMember({"S", "M", "P", "all"}));
  cmd->add_option("--mode", a->mode, "train, generate, gemm or all")
      ->capture_default_str()
      ->check(CLI::IsMember({"train", "generate", "gemm", "all"}));
  cmd->add_option("--repeats", a->repeats, "Timed steps (0: by model size)");
  cmd->add_option("--streams", a->streams, "Generation streams to measure")->capture_default_str()->check(CLI::Range(1, 4096));
  cmd->add_flag("--json", a->json, "One JSON object per line");
  cmd->add_flag("--vocabulary", a->vocabulary,
                "Training: a movement vocabulary's steps (chor train --vocabulary: the VAE around the model, phrases of "
                "32 frames, codes of 32)");
  cmd->add_flag("--bf16", a->bf16,
                "Generate and train with bfloat16 products (float32 sums), where the CPU has AVX512_BF16");
  cmd->add_option("--batch", a->batch, "Training: windows per step (0: the config's; under mpirun, over all ranks)")
      ->check(CLI::Range(0, 100000));
  cmd->add_option("--bucket-mb", a->bucket_mb, "Under mpirun: MiB of gradients per sum")
      ->capture_default_str()
      ->check(CLI::Range(1, 1024));
  cmd->add_flag("--no-overlap", a->no_overlap, "Under mpirun: sum the gradients after the backward pass, not during it");
  cmd->callback([a] {
    const std::unique_ptr<train::Collective> job = train::join_job();  // mpirun: data-parallel steps
    run_bench(*a, *job);
  });
}

}  // namespace chor::cli
