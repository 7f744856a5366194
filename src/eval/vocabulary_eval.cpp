#include "eval/vocabulary_eval.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <set>

#include <fmt/format.h>

#include "common/errors.hpp"
#include "generate/compose.hpp"
#include "generate/notation.hpp"
#include "model/model.hpp"
#include "model/partner_encoding.hpp"
#include "model/vocabulary_file.hpp"
#include "motion/augment.hpp"
#include "motion/clip_store.hpp"
#include "motion/corpus.hpp"

namespace chor::eval {

namespace fs = std::filesystem;
using nlohmann::json;

void VocabularyEvalSettings::validate() const {
  if (!(shift_seconds > 0 && shift_seconds <= 10)) throw ParameterError("--shift-seconds: must be above 0 and at most 10");
  if (neighbours < 1 || neighbours > 100) throw ParameterError("--neighbours: must be 1 to 100");
  if (!(max_seconds > 0 && max_seconds <= 3600)) throw ParameterError("--seconds: must be above 0 and at most 3600");
  generation.validate();
}

std::vector<float> facing_frames(const Clip& clip, int root, std::pair<int, int> hips) {
  std::vector<float> out(clip.positions.size());
  const std::size_t J = clip.joints();
  for (std::size_t t = 0; t < clip.frames(); ++t) {
    const float* f = clip.frame(t);
    const float hx = f[hips.first * 3] - f[hips.second * 3], hz = f[hips.first * 3 + 2] - f[hips.second * 3 + 2];
    const double a = std::atan2(hz, hx), c = std::cos(a), s = std::sin(a);
    for (std::size_t j = 0; j < J; ++j) {
      const double x = f[j * 3] - f[root * 3], y = f[j * 3 + 1] - f[root * 3 + 1], z = f[j * 3 + 2] - f[root * 3 + 2];
      float* o = out.data() + (t * J + j) * 3;
      o[0] = static_cast<float>(x * c + z * s);
      o[1] = static_cast<float>(y);
      o[2] = static_cast<float>(-x * s + z * c);
    }
  }
  return out;
}

namespace {

struct Figures {
  std::vector<float> pose, spread, speed;
};

Figures figures_of(const Clip& clip, const std::vector<float>& facing, std::size_t values, double fps) {
  Figures f{std::vector<float>(values, 0), std::vector<float>(values, 0), std::vector<float>(values / 3, 0)};
  const std::size_t T = clip.frames();
  for (std::size_t t = 0; t < T; ++t)
    for (std::size_t i = 0; i < values; ++i) f.pose[i] += facing[t * values + i] / static_cast<float>(T);
  for (std::size_t t = 0; t < T; ++t)
    for (std::size_t i = 0; i < values; ++i) {
      const float d = facing[t * values + i] - f.pose[i];
      f.spread[i] += d * d / static_cast<float>(T);
    }
  for (float& s : f.spread) s = std::sqrt(s);
  for (std::size_t t = 1; t < T; ++t)
    for (std::size_t j = 0; j < values / 3; ++j)
      f.speed[j] += static_cast<float>(point_distance(clip.frame(t) + j * 3, clip.frame(t - 1) + j * 3) * fps / (T - 1));
  return f;
}

// A corpus take as the evaluation reads it: its frames turned to face one way, its score.
struct Take {
  std::string name, style;
  bool held_out = false;
  Clip clip;                   // at most max_seconds
  std::vector<float> facing;   // [frames, joints * 3] root-relative, hip line along x
  generate::Score score;       // its whole phrases from frame 0
  Figures figures;             // what a composed take of another style is set beside
};

struct Context {
  const model::Model& model;
  const model::Vocabulary& vocabulary;
  std::pair<int, int> hips;
  std::size_t P = 0, values = 0;
  std::vector<Take> takes;
  // Every training phrase: its take and its index there.
  std::vector<std::pair<std::size_t, std::size_t>> training;
};

std::string style_of(const std::string& name) { return name.substr(0, name.find('/')); }

// Mean over frames and joints of the distance between two runs of facing frames.
double joint_error(const float* a, const float* b, std::size_t frames, std::size_t joints) {
  double sum = 0;
  for (std::size_t i = 0; i < frames * joints; ++i)
    sum += std::sqrt((a[i * 3] - b[i * 3]) * (a[i * 3] - b[i * 3]) + (a[i * 3 + 1] - b[i * 3 + 1]) * (a[i * 3 + 1] - b[i * 3 + 1]) +
                     (a[i * 3 + 2] - b[i * 3 + 2]) * (a[i * 3 + 2] - b[i * 3 + 2]));
  return frames * joints > 0 ? sum / static_cast<double>(frames * joints) : 0;
}

double code_distance(const std::vector<float>& a, const std::vector<float>& b) {
  double d = 0;
  for (std::size_t j = 0; j < a.size(); ++j) d += (a[j] - b[j]) * (a[j] - b[j]);
  return d;
}

Context read_takes(const model::Model& m, const model::Vocabulary& v, const Corpus& corpus, double max_seconds) {
  const auto hips = model::hip_joints(m.skeleton);
  if (!hips) throw InputError((m.run / "config.json").string(), 0, "skeleton", "has no hips to face a pose by");
  Context ctx{m, v, *hips, static_cast<std::size_t>(v.phrase_frames), m.skeleton.size() * 3, {}, {}};
  const std::size_t most = static_cast<std::size_t>(std::lround(max_seconds * m.fps));
  for (const CorpusClip& c : corpus.clips) {
    if (c.clip.frames() < ctx.P + 1) continue;
    Take take{c.clip.name, style_of(c.clip.name), c.split == Split::Validation,
              slice_frames(c.clip, 0, std::min(most, c.clip.frames())), {}, {}, {}};
    take.facing = facing_frames(take.clip, m.root, ctx.hips);
    take.score = generate::notate(m, v, take.clip);
    take.figures = figures_of(take.clip, take.facing, ctx.values, m.fps);
    if (!take.held_out)
      for (std::size_t k = 0; k < take.score.phrases.size(); ++k) ctx.training.emplace_back(ctx.takes.size(), k);
    ctx.takes.push_back(std::move(take));
  }
  return ctx;
}

const generate::ScorePhrase& phrase(const Context& ctx, std::pair<std::size_t, std::size_t> at) {
  return ctx.takes[at.first].score.phrases[at.second];
}

// The `count` nearest training phrases to z, skipping those `skip` says.
template <typename Skip>
std::vector<std::size_t> nearest_training(const Context& ctx, const std::vector<float>& z, std::size_t count, Skip skip) {
  std::vector<std::pair<double, std::size_t>> d;
  for (std::size_t i = 0; i < ctx.training.size(); ++i)
    if (!skip(i)) d.emplace_back(code_distance(z, phrase(ctx, ctx.training[i]).z), i);
  count = std::min(count, d.size());
  std::partial_sort(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(count), d.end());
  std::vector<std::size_t> out(count);
  for (std::size_t i = 0; i < count; ++i) out[i] = d[i].second;
  return out;
}

// ---------------------------------------------------------------- reconstruction and the take's figures

double distance(const std::vector<float>& a, const std::vector<float>& b) { return std::sqrt(code_distance(a, b)); }

constexpr double kFar = 1e300;  // no take to be near

// The least distance from `f` to a take that `counts`, in each figure: pose, spread, speed (kFar: none).
template <typename Counts>
std::array<double, 3> nearest_figures(const Context& ctx, const Figures& f, Counts counts) {
  std::array<double, 3> best{kFar, kFar, kFar};
  for (const Take& o : ctx.takes) {
    if (!counts(o)) continue;
    best[0] = std::min(best[0], distance(f.pose, o.figures.pose));
    best[1] = std::min(best[1], distance(f.spread, o.figures.spread));
    best[2] = std::min(best[2], distance(f.speed, o.figures.speed));
  }
  return best;
}

// See TakeMatch::recorded_nearer.
std::optional<bool> recorded_nearer(const Context& ctx, const Take& take) {
  const std::string recording = recording_name(take.name);
  const auto same = nearest_figures(ctx, take.figures, [&](const Take& o) {
    return o.style == take.style && recording_name(o.name) != recording;
  });
  if (same[0] == kFar) return std::nullopt;
  const auto other = nearest_figures(ctx, take.figures, [&](const Take& o) { return o.style != take.style; });
  return same[0] < other[0] && same[1] < other[1] && same[2] < other[2];
}

// Take `t` composed from its own score (from frame 1, its frame 0 the start) and measured against itself.
void compose_take(const Context& ctx, std::size_t t, const VocabularyEvalSettings& s, Reconstruction& r,
                  TakeMatch& match) {
  const Take& take = ctx.takes[t];
  const Clip body = slice_frames(take.clip, 1, take.clip.frames());
  const generate::Score score = generate::notate(ctx.model, ctx.vocabulary, body);
  generate::Settings settings = s.generation;
  settings.variations = 1;
  settings.seed = s.generation.seed + t;
  const Clip composed = generate::compose(ctx.model, generate::score_codes(score, ctx.vocabulary, {}, take.name),
                                          slice_frames(take.clip, 0, 1), settings, "composed")[0];
  const std::size_t n = composed.frames(), J = ctx.values / 3;
  const std::vector<float> mine = facing_frames(composed, ctx.model.root, ctx.hips);
  const float* real = take.facing.data() + ctx.values;  // from frame 1
  for (std::size_t k = 0; k < score.phrases.size(); ++k) {
    const float* truth = real + k * ctx.P * ctx.values;
    const auto near = nearest_training(ctx, score.phrases[k].z, 1, [](std::size_t) { return false; });
    const auto [take_at, index] = ctx.training[near.front()];
    const float* other = ctx.takes[take_at].facing.data() + index * ctx.P * ctx.values;
    std::vector<float> still(ctx.P * ctx.values, 0);
    for (std::size_t f = 0; f < ctx.P; ++f)
      for (std::size_t i = 0; i < ctx.values; ++i) still[i] += truth[f * ctx.values + i] / static_cast<float>(ctx.P);
    for (std::size_t f = 1; f < ctx.P; ++f) std::copy_n(still.begin(), ctx.values, still.begin() + f * ctx.values);
    r.composed_m += joint_error(mine.data() + k * ctx.P * ctx.values, truth, ctx.P, J);
    r.nearest_training_m += joint_error(other, truth, ctx.P, J);
    r.mean_pose_m += joint_error(still.data(), truth, ctx.P, J);
    ++r.phrases;
  }
  const Clip real_clip = slice_frames(take.clip, 1, 1 + n);
  const Figures own = figures_of(real_clip, std::vector<float>(real, real + n * ctx.values), ctx.values, ctx.model.fps);
  const Figures dance = figures_of(composed, mine, ctx.values, ctx.model.fps);
  const auto other = nearest_figures(ctx, dance, [&](const Take& o) { return o.style != take.style; });
  match = {take.name, distance(dance.pose, own.pose), other[0], distance(dance.spread, own.spread), other[1],
           distance(dance.speed, own.speed), other[2], std::nullopt};
  match.recorded_nearer = recorded_nearer(ctx, take);
}

// ---------------------------------------------------------------- stability

// Each symbol's mirror: the symbol its prototype, mirrored, is notated as.
std::map<std::string, std::string> mirror_symbols(const Context& ctx, const MirrorMap& map) {
  std::map<std::string, std::string> out;
  for (std::size_t k = 0; k < ctx.vocabulary.symbols.size(); ++k) {
    const Clip phrase = model::prototype_clip(ctx.vocabulary, k, ctx.model.skeleton);
    out[phrase.name] = generate::notate(ctx.model, ctx.vocabulary, mirror_clip(phrase, map)).phrases.front().symbol;
  }
  return out;
}

Stability stability_of(const Context& ctx, const VocabularyEvalSettings& s) {
  Stability out;
  const std::size_t shift = static_cast<std::size_t>(std::max(1L, std::lround(s.shift_seconds * ctx.model.fps)));
  const MirrorMap map = mirror_map(ctx.model.skeleton);
  const auto mirror = mirror_symbols(ctx, map);
  for (const auto& [a, b] : mirror) out.mirror_pairs += mirror.at(b) == a;
  std::size_t shift_kept = 0, mirror_kept = 0;
  for (const Take& take : ctx.takes) {
    if (!take.held_out) continue;
    if (take.clip.frames() >= shift + ctx.P) {
      const generate::Score later =
          generate::notate(ctx.model, ctx.vocabulary, slice_frames(take.clip, shift, take.clip.frames()));
      for (std::size_t k = 0; k < later.phrases.size(); ++k, ++out.shift_phrases)
        shift_kept += later.phrases[k].symbol == take.score.phrases[k].symbol;
    }
    const generate::Score mirrored = generate::notate(ctx.model, ctx.vocabulary, mirror_clip(take.clip, map));
    for (std::size_t k = 0; k < mirrored.phrases.size(); ++k) {
      const std::string& symbol = take.score.phrases[k].symbol;
      if (mirror.at(mirror.at(symbol)) != symbol) continue;  // unpaired
      ++out.mirror_phrases;
      mirror_kept += mirrored.phrases[k].symbol == mirror.at(symbol);
    }
  }
  out.shift_kept = out.shift_phrases ? static_cast<double>(shift_kept) / out.shift_phrases : 0;
  out.mirror_kept = out.mirror_phrases ? static_cast<double>(mirror_kept) / out.mirror_phrases : 0;
  return out;
}

// ---------------------------------------------------------------- retrieval and styles

Retrieval retrieval_of(const Context& ctx, std::size_t k) {
  Retrieval r;
  const std::size_t n = ctx.training.size();
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t take = ctx.training[i].first, index = ctx.training[i].second;
    const auto skip = [&](std::size_t j) {  // itself and its neighbours in time
      return ctx.training[j].first == take && ctx.training[j].second + 1 >= index && ctx.training[j].second <= index + 1;
    };
    std::size_t same = 0, candidates = 0, same_candidates = 0;
    for (std::size_t j : nearest_training(ctx, phrase(ctx, ctx.training[i]).z, k, skip)) same += ctx.training[j].first == take;
    for (std::size_t j = 0; j < n; ++j)
      if (!skip(j)) ++candidates, same_candidates += ctx.training[j].first == take;
    r.same_take += static_cast<double>(same) / static_cast<double>(k) / static_cast<double>(n);
    r.same_take_chance += candidates ? static_cast<double>(same_candidates) / candidates / static_cast<double>(n) : 0;
  }
  std::map<std::string, double> share;
  for (const auto& at : ctx.training) share[ctx.takes[at.first].style] += 1.0 / static_cast<double>(n);
  std::size_t held = 0;
  for (const Take& take : ctx.takes) {
    if (!take.held_out) continue;
    for (const generate::ScorePhrase& p : take.score.phrases) {
      std::size_t same = 0;
      for (std::size_t j : nearest_training(ctx, p.z, k, [](std::size_t) { return false; }))
        same += ctx.takes[ctx.training[j].first].style == take.style;
      r.same_style += static_cast<double>(same) / static_cast<double>(k);
      r.same_style_chance += share[take.style];
      ++held;
    }
  }
  if (held) r.same_style /= static_cast<double>(held), r.same_style_chance /= static_cast<double>(held);
  return r;
}

double entropy(const std::map<std::string, double>& counts, double total) {
  double h = 0;
  for (const auto& [_, c] : counts)
    if (c > 0) h -= c / total * std::log(c / total);
  return h;
}

StyleSeparation styles_of(const Context& ctx) {
  StyleSeparation out;
  std::map<std::string, std::map<std::string, double>> by_symbol;  // symbol -> style -> phrases
  std::map<std::string, double> symbols, styles;
  for (const auto& at : ctx.training) {
    const std::string& style = ctx.takes[at.first].style;
    const std::string& symbol = phrase(ctx, at).symbol;
    by_symbol[symbol][style] += 1, symbols[symbol] += 1, styles[style] += 1;
  }
  const double n = static_cast<double>(ctx.training.size());
  double mutual = 0;
  std::map<std::string, std::string> majority;
  for (const auto& [symbol, counts] : by_symbol) {
    double most = 0;
    for (const auto& [style, c] : counts) {
      mutual += c / n * std::log(c * n / (symbols[symbol] * styles[style]));
      if (c > most) most = c, majority[symbol] = style;
    }
    out.purity += most / n;
  }
  const double h = 0.5 * (entropy(symbols, n) + entropy(styles, n));
  out.nmi = h > 0 ? mutual / h : 0;
  std::string common;
  for (const auto& [style, c] : styles) {
    out.styles.push_back(style);
    if (common.empty() || c > styles[common]) common = style;
  }
  std::size_t held = 0, right = 0, baseline = 0;
  for (const Take& take : ctx.takes) {
    if (!take.held_out) continue;
    for (const generate::ScorePhrase& p : take.score.phrases) {
      const auto it = majority.find(p.symbol);
      right += (it == majority.end() ? common : it->second) == take.style;
      baseline += common == take.style;
      ++held;
    }
  }
  out.held_out_accuracy = held ? static_cast<double>(right) / held : 0;
  out.majority_baseline = held ? static_cast<double>(baseline) / held : 0;
  return out;
}

void read_metrics(const fs::path& run, VocabularyReport& r) {
  const fs::path file = run / "metrics.json";
  const json v = read_json_file(file).at("vocabulary");
  r.nll_own = v.at("val_nll").get<double>();
  r.nll_shuffled = v.at("val_nll_shuffled_z").get<double>();
  r.nll_zero = v.at("val_nll_zero_z").get<double>();
  r.active_units = v.at("active_units").get<int>();
}

}  // namespace

VocabularyReport evaluate_vocabulary(const fs::path& run, const fs::path& corpus_path,
                                     const VocabularyEvalSettings& settings) {
  settings.validate();
  const model::Model m = model::load_run(run, settings.checkpoint);
  generate::require_vocabulary(m, "eval --vocabulary");
  const model::Vocabulary v = model::load_vocabulary(run);
  const Corpus corpus = load_corpus(corpus_path);
  const std::string corpus_file = (corpus_path / "corpus.json").string();
  if (!corpus.skeleton.same_joints(m.skeleton) || std::abs(corpus.fps - m.fps) > 1e-6)
    throw InputError(corpus_file, 0, "skeleton", fmt::format("is not the model's ({} joints at {:g} fps)",
                                                             m.skeleton.size(), m.fps));
  Context ctx = read_takes(m, v, corpus, settings.max_seconds);
  VocabularyReport r;
  r.model = run.string();
  r.corpus = corpus_path.string();
  r.checkpoint = m.checkpoint;
  r.settings = settings;
  std::set<std::string> used;
  for (std::size_t t = 0; t < ctx.takes.size(); ++t) {
    if (!ctx.takes[t].held_out) continue;
    r.takes.push_back(ctx.takes[t].name);
    for (const generate::ScorePhrase& p : ctx.takes[t].score.phrases) used.insert(p.symbol);
    TakeMatch match;
    compose_take(ctx, t, settings, r.reconstruction, match);
    r.matches.push_back(match);
  }
  if (r.takes.empty() || ctx.training.empty())
    throw InputError(corpus_file, 0, "clips", "needs training and validation clips a phrase long or more");
  const double phrases = static_cast<double>(r.reconstruction.phrases);
  r.reconstruction.composed_m /= phrases;
  r.reconstruction.nearest_training_m /= phrases;
  r.reconstruction.mean_pose_m /= phrases;
  r.symbols = v.symbols.size();
  r.distinct_held_out = used.size();
  r.latent = v.latent;
  read_metrics(run, r);
  r.stability = stability_of(ctx, settings);
  r.retrieval = retrieval_of(ctx, static_cast<std::size_t>(settings.neighbours));
  r.styles = styles_of(ctx);
  return r;
}

std::vector<VocabularyTarget> vocabulary_targets(const VocabularyReport& r) {
  std::vector<VocabularyTarget> out;
  const auto nearer = static_cast<double>(std::count_if(r.matches.begin(), r.matches.end(),
                                                        [](const TakeMatch& m) { return m.nearer(); }));
  const double takes = static_cast<double>(r.matches.size());
  out.push_back({"composed takes nearer their own than other styles'", "all", nearer / takes, 1, nearer == takes});
  out.push_back({"symbols kept under a time shift", ">= 0.60", r.stability.shift_kept, 0.6, r.stability.shift_kept >= 0.6});
  const double distinct = static_cast<double>(r.distinct_held_out);
  out.push_back({"distinct symbols in the held-out scores", ">= 8", distinct, 8, distinct >= 8});
  const double margin = r.nll_shuffled - r.nll_own;
  out.push_back({"NLL/frame: shuffled codes less own codes", ">= 0.5", margin, 0.5, margin >= 0.5});
  return out;
}

json to_json(const VocabularyReport& r) {
  json matches = json::array();
  for (const TakeMatch& m : r.matches)
    matches.push_back({{"take", m.take},
                       {"pose_m", {{"own", m.pose_own}, {"other_style", m.pose_other}}},
                       {"spread_m", {{"own", m.spread_own}, {"other_style", m.spread_other}}},
                       {"speed_mps", {{"own", m.speed_own}, {"other_style", m.speed_other}}},
                       {"nearer", m.nearer()},
                       {"recorded_nearer", m.recorded_nearer ? json(*m.recorded_nearer) : json(nullptr)}});
  json targets = json::array();
  for (const VocabularyTarget& t : vocabulary_targets(r))
    targets.push_back({{"measure", t.measure}, {"bound", t.bound}, {"value", t.value}, {"met", t.met}});
  const Reconstruction& rec = r.reconstruction;
  const Stability& st = r.stability;
  return {{"format", "chor.eval.vocabulary"},
          {"version", 1},
          {"model", r.model},
          {"checkpoint", r.checkpoint},
          {"corpus", r.corpus},
          {"held_out", r.takes},
          {"settings", {{"shift_seconds", r.settings.shift_seconds}, {"neighbours", r.settings.neighbours},
                        {"max_seconds", r.settings.max_seconds}, {"generation", generate::to_json(r.settings.generation)}}},
          {"symbols", r.symbols},
          {"distinct_held_out_symbols", r.distinct_held_out},
          {"nll_per_frame", {{"own", r.nll_own}, {"shuffled", r.nll_shuffled}, {"zero", r.nll_zero}}},
          {"active_units", r.active_units},
          {"latent", r.latent},
          {"reconstruction_m", {{"phrases", rec.phrases}, {"composed", rec.composed_m},
                                {"nearest_training_phrase", rec.nearest_training_m}, {"mean_pose", rec.mean_pose_m}}},
          {"stability", {{"shift_phrases", st.shift_phrases}, {"shift_kept", st.shift_kept},
                         {"mirror_pairs", st.mirror_pairs}, {"mirror_phrases", st.mirror_phrases},
                         {"mirror_kept", st.mirror_kept}}},
          {"retrieval", {{"same_take", r.retrieval.same_take}, {"same_take_chance", r.retrieval.same_take_chance},
                         {"same_style", r.retrieval.same_style}, {"same_style_chance", r.retrieval.same_style_chance}}},
          {"styles", {{"styles", r.styles.styles}, {"purity", r.styles.purity}, {"nmi", r.styles.nmi},
                      {"held_out_accuracy", r.styles.held_out_accuracy},
                      {"majority_baseline", r.styles.majority_baseline}}},
          {"matches", matches},
          {"targets", targets}};
}

}  // namespace chor::eval
