// chor eval --duet: a partner model on a couple corpus's held-out takes. Each
// take's leader is given; the model dances its partner from the real
// follower's first second on, and the couple's figures (couple.hpp) and the
// follower's solo figures (metrics.hpp) are set beside real couples,
// baseline 1 (a partner model trained with its leader zeroed) and baseline 2
// (real followers of other takes, shuffled across the takes).
#pragma once
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "eval/classifier.hpp"
#include "eval/couple.hpp"
#include "eval/grounding.hpp"
#include "generate/settings.hpp"

namespace chor::eval {

struct DuetSettings {
  double start_seconds = 1;     // of the real follower, read before the partner dances
  double max_seconds = 120;     // of each take, from its start
  std::string checkpoint = "best";
  // How the partners are danced, as chor generate --partner-of dances them:
  // partners for each held-out leader (variations), the seed of the sampling
  // (take i draws with seed + i), the sampling and frame settings, the reach
  // (none: each model's own). frames and include_prime are not read: a
  // partner dances its leader's take.
  generate::Settings generation{.variations = 3, .rigid = true};
  void validate() const;        // ParameterError naming the option
};

// The follower's own figures: is it still a dancer?
struct SoloFigures {
  double stretch_m = 0;       // mean change of the real followers' rigid distances (metrics.hpp)
  double speed_mps = 0;       // mean joint speed
  double jerk_mps3 = 0;
  double skating = 0;         // share of frame steps a planted foot slides
  Grounding ground;           // on the floor, root height, knee bend (grounding.hpp)
  // The classifier two-sample test (classifier.hpp): these followers against
  // the real held-out ones; for the real followers, the corpus's training
  // takes' followers against them (the level of other real dance). nullopt
  // when too few windows, and for baseline 2 (its followers are the real ones).
  std::optional<TwoSampleTest> classifier;
};

struct DuetMethod {
  std::string name;           // "real", "model", "leader zeroed (baseline 1)", "shuffled partners (baseline 2)"
  std::size_t couples = 0;    // couples measured (takes x variations)
  CoupleStats couple;         // each figure the frame-weighted mean over the couples
  SoloFigures follower;
};

struct DuetReport {
  std::string model, corpus, baseline;  // baseline: the zeroed run, or empty
  DuetSettings settings;
  std::string checkpoint;               // the model's checkpoint read (model::Model::checkpoint)
  std::vector<std::string> takes;       // the held-out takes
  std::vector<DuetMethod> methods;
};

// Issue 16's targets for the model's partners, against the real couples (and
// baseline 1 where it was measured): each with the model's value, the bound
// it must meet, and whether it does.
struct DuetTarget {
  std::string measure, bound;
  double value = 0, limit = 0;
  bool met = false;
};
std::vector<DuetTarget> duet_targets(const DuetReport& report);

// InputError naming the file for a corpus that is not of couples, a solo
// model, or one without validation takes (baseline 2 needs two).
DuetReport evaluate_duet(const std::filesystem::path& model, const std::optional<std::filesystem::path>& zeroed,
                         const std::filesystem::path& corpus, const DuetSettings& settings);

nlohmann::json to_json(const DuetReport& report);

}  // namespace chor::eval
