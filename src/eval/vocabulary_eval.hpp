// chor eval --vocabulary (issue 32): how well a movement vocabulary notates
// and dances a corpus's held-out takes. Every recording is notated as chor
// notate does (its whole phrases from its first frame); poses are compared
// root-relative and turned to face one way (each frame's hip line along x), so
// that a phrase danced facing elsewhere is the same phrase.
#pragma once
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "generate/settings.hpp"
#include "motion/clip.hpp"

namespace chor::eval {

// A clip's frames as the evaluation compares them, [frames, joints * 3]: less its root joint, each turned
// about the vertical so that its hip line (hips.first's position less hips.second's) lies along +x.
std::vector<float> facing_frames(const Clip& clip, int root, std::pair<int, int> hips);

struct VocabularyEvalSettings {
  double shift_seconds = 0.1;   // the time shift symbols should survive
  int neighbours = 5;           // training phrases retrieved for each phrase
  double max_seconds = 120;     // of each held-out take, composed and measured
  std::string checkpoint = "best";
  generate::Settings generation{};  // how each take's score is danced (chor compose's flags)
  void validate() const;        // ParameterError naming the option
};

// Root-relative mean joint error per frame, metres: the composed phrases against the take's own, beside two
// baselines, the nearest training phrase in code and the phrase's own mean pose held still.
struct Reconstruction {
  std::size_t phrases = 0;
  double composed_m = 0, nearest_training_m = 0, mean_pose_m = 0;
};

// Shares of held-out phrases whose symbol is kept: under a shift of shift_seconds (phrase k against phrase k
// of the recording from shift_seconds on), and under mirroring, over the phrases whose symbol the vocabulary
// pairs with a mirror (a symbol's mirror: the symbol its mirrored prototype is notated as, paired where the
// mirror's mirror is the symbol itself).
struct Stability {
  std::size_t shift_phrases = 0, mirror_phrases = 0, mirror_pairs = 0;
  double shift_kept = 0, mirror_kept = 0;
};

// Precision of the `neighbours` nearest training phrases in code: from the same take (training phrases, their
// own take's neighbours in time left out), and of the same style (held-out phrases); each beside chance.
struct Retrieval {
  double same_take = 0, same_take_chance = 0, same_style = 0, same_style_chance = 0;
};

// How the symbols split the corpus's styles (a clip's folder: salsa, indian, martial): the symbols' purity and
// normalized mutual information with style over the training phrases, and a held-out phrase's style read as
// its symbol's most frequent one, beside always guessing the most frequent style.
struct StyleSeparation {
  std::vector<std::string> styles;
  double purity = 0, nmi = 0, held_out_accuracy = 0, majority_baseline = 0;
};

// A held-out take composed from its own score, against the take and the nearest take of another style, in
// each of three figures: the mean pose, the pose's spread (per value std) and the joints' mean speeds.
struct TakeMatch {
  std::string take;
  double pose_own = 0, pose_other = 0, spread_own = 0, spread_other = 0, speed_own = 0, speed_other = 0;
  // What recorded dance reaches: whether another recorded take of its style (not a part of the same
  // recording) is nearer the take than every take of another style, in all three; none without one.
  std::optional<bool> recorded_nearer;
  bool nearer() const { return pose_own < pose_other && spread_own < spread_other && speed_own < speed_other; }
};

struct VocabularyReport {
  std::string model, corpus, checkpoint;
  VocabularyEvalSettings settings;
  std::vector<std::string> takes;      // held out
  std::size_t symbols = 0, distinct_held_out = 0;
  double nll_own = 0, nll_shuffled = 0, nll_zero = 0;  // metrics.json's held-out NLL per frame
  int active_units = 0, latent = 0;
  Reconstruction reconstruction;
  Stability stability;
  Retrieval retrieval;
  StyleSeparation styles;
  std::vector<TakeMatch> matches;
};

// InputError naming the file for a corpus without validation takes, a run that is not a vocabulary (or one
// without prototypes) or a corpus on another skeleton or rate than the model's.
VocabularyReport evaluate_vocabulary(const std::filesystem::path& model, const std::filesystem::path& corpus,
                                     const VocabularyEvalSettings& settings);

// Issue 32's targets, each with its value, bound and whether it is met.
struct VocabularyTarget {
  std::string measure, bound;
  double value = 0, limit = 0;
  bool met = false;
};
std::vector<VocabularyTarget> vocabulary_targets(const VocabularyReport& report);

nlohmann::json to_json(const VocabularyReport& report);

}  // namespace chor::eval
