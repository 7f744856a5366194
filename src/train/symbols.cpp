#include "train/symbols.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <stdexcept>

#include <fmt/format.h>

namespace chor::train {

namespace {

double squared_distance(const float* a, const float* b, int n) {
  double d2 = 0;
  for (int j = 0; j < n; ++j) d2 += (static_cast<double>(a[j]) - b[j]) * (static_cast<double>(a[j]) - b[j]);
  return d2;
}

// k-means++: the first centre at random, each next one drawn with probability proportional to its squared distance.
std::vector<float> seed_centres(const PhraseCodes& c, std::size_t k, std::mt19937_64& rng) {
  const std::size_t n = c.phrases.size(), Z = static_cast<std::size_t>(c.latent);
  std::vector<float> centres;
  std::vector<double> nearest(n, std::numeric_limits<double>::infinity());
  std::size_t pick = std::uniform_int_distribution<std::size_t>(0, n - 1)(rng);
  while (centres.size() < k * Z) {
    centres.insert(centres.end(), c.z.begin() + static_cast<std::ptrdiff_t>(pick * Z),
                   c.z.begin() + static_cast<std::ptrdiff_t>((pick + 1) * Z));
    for (std::size_t i = 0; i < n; ++i)
      nearest[i] = std::min(nearest[i], squared_distance(&c.z[i * Z], &centres[centres.size() - Z], c.latent));
    const double total = std::accumulate(nearest.begin(), nearest.end(), 0.0);
    if (!(total > 0)) break;  // fewer distinct codes than k
    pick = std::discrete_distribution<std::size_t>(nearest.begin(), nearest.end())(rng);
  }
  return centres;
}

// Lloyd's iterations until no phrase changes cluster (at most 100): each phrase's cluster.
std::vector<std::size_t> lloyd(const PhraseCodes& c, std::vector<float>& centres) {
  const std::size_t n = c.phrases.size(), Z = static_cast<std::size_t>(c.latent), k = centres.size() / Z;
  std::vector<std::size_t> of(n, k);
  for (int iteration = 0; iteration < 100; ++iteration) {
    bool moved = false;
    for (std::size_t i = 0; i < n; ++i) {
      std::size_t best = 0;
      double d = std::numeric_limits<double>::infinity();
      for (std::size_t m = 0; m < k; ++m) {
        const double dm = squared_distance(&c.z[i * Z], &centres[m * Z], c.latent);
        if (dm < d) d = dm, best = m;
      }
      moved |= of[i] != best;
      of[i] = best;
    }
    if (!moved) break;
    std::vector<double> sums(k * Z, 0.0);
    std::vector<long> counts(k, 0);
    for (std::size_t i = 0; i < n; ++i) {
      ++counts[of[i]];
      for (std::size_t j = 0; j < Z; ++j) sums[of[i] * Z + j] += c.z[i * Z + j];
    }
    for (std::size_t m = 0; m < k; ++m)
      for (std::size_t j = 0; j < Z && counts[m] > 0; ++j) centres[m * Z + j] = static_cast<float>(sums[m * Z + j] / counts[m]);
  }
  return of;
}

}  // namespace

PhraseCodes phrase_codes(const nn::VaeLayout& layout, const std::vector<float>& params, const Sequences& seqs,
                         int batch) {
  PhraseCodes out;
  out.latent = layout.config.latent();
  const std::size_t P = layout.config.phrase, c = static_cast<std::size_t>(seqs.dims);
  std::vector<const float*> starts;
  for (std::size_t clip = 0; clip < seqs.frames.size(); ++clip)
    for (std::size_t t = 0; t + P <= seqs.length(clip); t += P) {
      starts.push_back(seqs.frames[clip].data() + t * c);
      out.phrases.push_back({seqs.names[clip], static_cast<long>(t)});
    }
  out.z = nn::vae_phrase_codes(layout, params.data(), starts, batch);
  return out;
}

model::Vocabulary learn_symbols(const PhraseCodes& codes, int symbols, std::uint64_t seed, double fps,
                                int phrase_frames) {
  model::Vocabulary v;
  v.fps = fps;
  v.phrase_frames = phrase_frames;
  v.latent = codes.latent;
  v.phrases = static_cast<long>(codes.phrases.size());
  if (codes.phrases.empty()) return v;
  const std::size_t Z = static_cast<std::size_t>(codes.latent);
  std::mt19937_64 rng(seed);
  std::vector<float> centres = seed_centres(codes, std::min<std::size_t>(symbols, codes.phrases.size()), rng);
  const std::vector<std::size_t> of = lloyd(codes, centres);
  const std::size_t k = centres.size() / Z;
  std::vector<model::Symbol> found(k);
  std::vector<double> closest(k, std::numeric_limits<double>::infinity()), sum_d2(k, 0.0);
  for (std::size_t i = 0; i < codes.phrases.size(); ++i) {
    const std::size_t m = of[i];
    const double d2 = squared_distance(&codes.z[i * Z], &centres[m * Z], codes.latent);
    ++found[m].count;
    sum_d2[m] += d2;
    if (d2 < closest[m]) closest[m] = d2, found[m].prototype = codes.phrases[i];
  }
  for (std::size_t m = 0; m < k; ++m) {
    found[m].centroid.assign(centres.begin() + static_cast<std::ptrdiff_t>(m * Z),
                             centres.begin() + static_cast<std::ptrdiff_t>((m + 1) * Z));
    found[m].spread = found[m].count > 0 ? std::sqrt(sum_d2[m] / found[m].count) : 0;
  }
  std::erase_if(found, [](const model::Symbol& s) { return s.count == 0; });
  std::stable_sort(found.begin(), found.end(), [](const auto& a, const auto& b) { return a.count > b.count; });
  for (std::size_t m = 0; m < found.size(); ++m) found[m].name = fmt::format("M{:02d}", m);
  v.symbols = std::move(found);
  return v;
}

void add_prototype_phrases(const Corpus& corpus, model::Vocabulary& v) {
  const std::size_t P = static_cast<std::size_t>(v.phrase_frames);
  v.joints = static_cast<int>(corpus.skeleton.size());
  for (model::Symbol& s : v.symbols) {
    const auto clip = std::find_if(corpus.clips.begin(), corpus.clips.end(), [&](const CorpusClip& c) {
      return c.split == Split::Train && c.clip.name == s.prototype.clip;
    });
    const std::size_t start = static_cast<std::size_t>(s.prototype.start);
    if (clip == corpus.clips.end() || start + P > clip->clip.frames())
      throw std::invalid_argument(fmt::format("add_prototype_phrases: {} frames {}-{} are not a training clip's",
                                              s.prototype.clip, start, start + P));
    const std::size_t values = clip->clip.joints() * 3;
    const auto begin = clip->clip.positions.begin() + static_cast<std::ptrdiff_t>(start * values);
    s.phrase.assign(begin, begin + static_cast<std::ptrdiff_t>(P * values));
  }
}

}  // namespace chor::train
