// chor eval's methods, each a way to dance from the held-out primes: the
// trained runs (model, MSE baseline, the paper's setup) generating as chor
// generate does, constant velocity extrapolating (the paper's eq. 7), and
// real held-out dance cut to the generated length; their validation on the
// corpus's held-out windows, and the Measurer that sets each method's figures
// (metrics.hpp, distribution.hpp, quality.hpp) into the report. Internal to
// eval/: evaluate.cpp runs them in order.
#pragma once
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "eval/evaluate.hpp"
#include "generate/generate.hpp"
#include "motion/corpus.hpp"

namespace chor::eval {

// Every method's clips (primes x variations), grouped by prime for diversity.
struct Generated {
  std::vector<Clip> clips;
  std::vector<ClipSet> by_prime() const;
  std::size_t variations = 1;
};

// The runs and the corpus, checked to fit each other.
struct Loaded {
  model::Model model;
  std::optional<model::Model> baseline, paper;
  Corpus corpus;
  std::string corpus_file;
};

// A network on the corpus's validation windows (those chor train validates
// on), read in its own coordinates and normalization; eq. (7) on the same windows.
Validation validate_network(const model::Model& m, const Corpus& corpus);
Validation validate_constant_velocity(const model::Model& m, const Corpus& corpus, const Validation& model);

// Prime i's generation settings: the eval's, `frames` long, drawn from `seed`, without the prime.
generate::Settings generation_settings(const Settings& s, long frames, std::uint64_t seed);
// K continuations of each prime by a network (prime i drawn with seed + i), by constant velocity
// (K identical ones), and the held-out clips each cut to `frames`.
Generated generate_from(const model::Model& model, const std::vector<Clip>& primes, const Settings& s, long frames);
Generated constant_velocity_from(const std::vector<Clip>& primes, const Settings& s, long frames);
Generated real_dance(const Corpus& corpus, long frames);

// `mdn` or `mse` after the run's head.
std::string network_label(const model::Model& m, const char* mdn, const char* mse);

// Where each method's figures are gathered, against one reference (the
// training frames' bones, rigid pairs, floor, energy, novelty windows).
class Measurer {
 public:
  // frames: the length real held-out dance is cut to, the windows the classifier tells generated dance from.
  Measurer(Report& report, const Corpus& corpus, const std::string& file, long frames,
           const std::function<void(const std::string&)>& progress);
  void say(const std::string& line) const {
    if (progress_) progress_(line);
  }
  // per_minute: generated methods get their figures minute by minute too (real held-out dance is one figure).
  void add(std::string key, std::string label, std::string run, std::optional<Validation> v, const Generated& g,
           bool per_minute = true);

 private:
  Report& report_;
  const std::function<void(const std::string&)>& progress_;
  NoveltyIndex index_;
  ClipSet training_;
  Generated held_out_;
};

// A trained run validated, then generating from the primes, measured.
void add_network(Measurer& m, const char* key, const std::string& label, const model::Model& net,
                 const Corpus& corpus, const std::vector<Clip>& primes, const Settings& s, long frames);
// The MSE LSTM (--baseline) and the paper's plain setup (--paper, sampled unbiased), where given.
void add_comparisons(Measurer& m, const Loaded& l, const std::vector<Clip>& primes, const Settings& s, long frames,
                     std::vector<std::string>& notes);

}  // namespace chor::eval
