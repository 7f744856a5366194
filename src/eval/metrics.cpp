#include "eval/metrics.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace chor::eval {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Means per time window, pooled over whatever the clips contribute to each.
class WindowSeries {
 public:
  void add(std::size_t window, double value) {
    if (window >= sum_.size()) {
      sum_.resize(window + 1, 0);
      count_.resize(window + 1, 0);
    }
    sum_[window] += value;
    ++count_[window];
  }
  std::vector<double> means() const {
    std::vector<double> m(sum_.size());
    for (std::size_t k = 0; k < m.size(); ++k) m[k] = count_[k] ? sum_[k] / static_cast<double>(count_[k]) : kNaN;
    return m;
  }

 private:
  std::vector<double> sum_;
  std::vector<std::size_t> count_;
};

const float* joint(const Clip& clip, std::size_t t, std::size_t j) { return clip.frame(t) + j * 3; }

// Mean over joints of each joint's distance between frame ta of a and frame tb of b.
double mean_joint_distance(const Clip& a, std::size_t ta, const Clip& b, std::size_t tb) {
  double sum = 0;
  for (std::size_t j = 0; j < a.joints(); ++j) sum += point_distance(joint(a, ta, j), joint(b, tb, j));
  return sum / static_cast<double>(a.joints());
}

const Skeleton& skeleton_of(const ClipSet& set) {
  if (set.empty()) throw std::invalid_argument("eval: an empty clip set has no skeleton");
  return set.clips.front()->skeleton;
}

// Calls visit(clip, frame) for at most max_frames frames of the set, evenly spread.
template <typename Visit>
void each_sampled_frame(const ClipSet& set, std::size_t max_frames, Visit visit) {
  const std::size_t total = set.frames();
  const std::size_t stride = std::max<std::size_t>(1, (total + max_frames - 1) / std::max<std::size_t>(1, max_frames));
  std::size_t index = 0;
  for (const Clip* c : set.clips)
    for (std::size_t t = 0; t < c->frames(); ++t, ++index)
      if (index % stride == 0) visit(*c, t);
}

int root_joint(const Skeleton& s) {
  const auto it = std::find(s.parents.begin(), s.parents.end(), -1);
  return it == s.parents.end() ? 0 : static_cast<int>(it - s.parents.begin());
}

}  // namespace

ClipSet::ClipSet(const std::vector<Clip>& all) {
  for (const Clip& c : all) clips.push_back(&c);
}

ClipSet::ClipSet(const Corpus& corpus, Split split) {
  for (const CorpusClip& c : corpus.clips)
    if (c.split == split) clips.push_back(&c.clip);
}

std::size_t ClipSet::frames() const {
  std::size_t n = 0;
  for (const Clip* c : clips) n += c->frames();
  return n;
}

std::size_t window_frames(double fps, double seconds) {
  return std::max<std::size_t>(1, static_cast<std::size_t>(std::llround(fps * seconds)));
}

double mean_value(const std::vector<double>& values) {
  double sum = 0;
  for (double x : values) sum += x;
  return values.empty() ? kNaN : sum / static_cast<double>(values.size());
}

double percentile(std::vector<double> values, double q) {
  if (values.empty()) return kNaN;
  std::sort(values.begin(), values.end());
  const double pos = std::clamp(q, 0.0, 1.0) * static_cast<double>(values.size() - 1);
  const std::size_t below = static_cast<std::size_t>(pos);
  const std::size_t above = std::min(below + 1, values.size() - 1);
  return values[below] + (pos - static_cast<double>(below)) * (values[above] - values[below]);
}

// ---------------------------------------------------------------- bone lengths and rigid distances

namespace {

// Per pair, its distance in each sampled frame (at most max_frames, evenly spread).
std::vector<std::vector<double>> sampled_distances(const ClipSet& clips, const std::vector<JointPair>& pairs,
                                                   std::size_t max_frames) {
  std::vector<std::vector<double>> d(pairs.size());
  each_sampled_frame(clips, max_frames, [&](const Clip& c, std::size_t t) {
    for (std::size_t p = 0; p < pairs.size(); ++p)
      d[p].push_back(joint_distance(c, t, pairs[p].first, pairs[p].second));
  });
  return d;
}

double std_of(const std::vector<double>& v) {
  const double m = mean_value(v);
  double sq = 0;
  for (double x : v) sq += (x - m) * (x - m);
  return v.empty() ? kNaN : std::sqrt(sq / static_cast<double>(v.size()));
}

}  // namespace

std::vector<double> reference_distances(const ClipSet& clips, const std::vector<JointPair>& pairs,
                                        std::size_t max_frames) {
  auto d = sampled_distances(clips, pairs, max_frames);
  std::vector<double> median(pairs.size());
  for (std::size_t p = 0; p < pairs.size(); ++p) median[p] = percentile(std::move(d[p]), 0.5);
  return median;
}

std::vector<double> reference_bone_lengths(const ClipSet& clips, std::size_t max_frames) {
  return reference_distances(clips, skeleton_of(clips).bones(), max_frames);
}

DistanceDeviation distance_deviation(const ClipSet& clips, const std::vector<JointPair>& pairs,
                                     const std::vector<double>& reference, double window_s) {
  if (reference.size() != pairs.size()) throw std::invalid_argument("distance_deviation: one reference per pair");
  DistanceDeviation r;
  r.window_s = window_s;
  std::vector<double> all;
  WindowSeries series;
  double relative = 0;
  std::size_t relative_count = 0;
  for (const Clip* c : clips.clips) {
    const std::size_t wf = window_frames(c->fps, window_s);
    for (std::size_t t = 0; t < c->frames(); ++t)
      for (std::size_t p = 0; p < pairs.size(); ++p) {
        const double d = std::abs(joint_distance(*c, t, pairs[p].first, pairs[p].second) - reference[p]);
        all.push_back(d);
        series.add(t / wf, d);
        if (reference[p] >= kMinBoneForPercent) {
          relative += d / reference[p];
          ++relative_count;
        }
      }
  }
  r.mean_m = mean_value(all);
  r.mean_percent = relative_count ? 100 * relative / static_cast<double>(relative_count) : kNaN;
  r.p95_m = percentile(std::move(all), 0.95);
  r.over_time_m = series.means();
  return r;
}

BoneDeviation bone_deviation(const ClipSet& clips, const std::vector<double>& reference, double window_s) {
  return distance_deviation(clips, skeleton_of(clips).bones(), reference, window_s);
}

std::vector<JointPair> rigid_candidates(const Skeleton& s) {
  std::vector<JointPair> pairs = s.bones();
  auto add = [&](int a, int b) {
    for (const JointPair& p : pairs)
      if ((p.first == a && p.second == b) || (p.first == b && p.second == a)) return;
    pairs.emplace_back(a, b);
  };
  const int n = static_cast<int>(s.size());
  for (int a = 0; a < n; ++a)
    for (int b = a + 1; b < n; ++b)
      if (s.parents[a] >= 0 && s.parents[a] == s.parents[b]) add(a, b);  // siblings
  for (int j = 0; j < n; ++j)
    if (s.parents[j] >= 0 && s.parents[s.parents[j]] >= 0) add(s.parents[s.parents[j]], j);  // grandparent
  return pairs;
}

RigidPairs rigid_pairs(const ClipSet& reference, double max_spread, std::size_t max_frames) {
  const std::vector<JointPair> candidates = rigid_candidates(skeleton_of(reference));
  auto d = sampled_distances(reference, candidates, max_frames);
  RigidPairs r;
  for (std::size_t p = 0; p < candidates.size(); ++p) {
    const double spread = std_of(d[p]);
    const double median = percentile(std::move(d[p]), 0.5);
    // A pair of joints at one place (median 0) has no spread to judge: left out.
    if (!(median > 0) || !(spread / median <= max_spread)) continue;
    r.pairs.push_back(candidates[p]);
    r.length_m.push_back(median);
    r.spread.push_back(spread / median);
  }
  return r;
}

// ---------------------------------------------------------------- energy and jerk

namespace {

// Mean joint speed (m/s) of the step from frame t-1 to frame t.
double step_speed(const Clip& c, std::size_t t) { return mean_joint_distance(c, t - 1, c, t) * c.fps; }

}  // namespace

double mean_joint_speed(const ClipSet& clips) {
  double sum = 0;
  std::size_t steps = 0;
  for (const Clip* c : clips.clips)
    for (std::size_t t = 1; t < c->frames(); ++t, ++steps) sum += step_speed(*c, t);
  return steps ? sum / static_cast<double>(steps) : kNaN;
}

// A window is window_s of frames; its speeds are those of the steps that end
// in it (so the first window has one step fewer).
Energy motion_energy(const ClipSet& clips, double freeze_below_mps, double window_s) {
  Energy e;
  e.freeze_below_mps = freeze_below_mps;
  e.window_s = window_s;
  e.mean_mps = mean_joint_speed(clips);
  WindowSeries series;
  std::size_t frozen = 0;
  e.min_window_mps = std::numeric_limits<double>::infinity();
  for (const Clip* c : clips.clips) {
    const std::size_t wf = window_frames(c->fps, window_s);
    for (std::size_t k = 0; (k + 1) * wf <= c->frames(); ++k) {
      double sum = 0;
      std::size_t steps = 0;
      for (std::size_t t = std::max<std::size_t>(1, k * wf); t < (k + 1) * wf; ++t, ++steps) sum += step_speed(*c, t);
      if (steps == 0) continue;  // a one-frame window has no motion to measure
      const double speed = sum / static_cast<double>(steps);
      series.add(k, speed);
      e.min_window_mps = std::min(e.min_window_mps, speed);
      frozen += speed < freeze_below_mps;
      ++e.windows;
    }
  }
  if (e.windows == 0) e.min_window_mps = kNaN;
  e.frozen_fraction = e.windows ? static_cast<double>(frozen) / static_cast<double>(e.windows) : kNaN;
  e.over_time_mps = series.means();
  return e;
}

double mean_jerk(const ClipSet& clips) {
  double sum = 0;
  std::size_t count = 0;
  for (const Clip* c : clips.clips) {
    const double fps3 = c->fps * c->fps * c->fps;
    for (std::size_t t = 3; t < c->frames(); ++t)
      for (std::size_t j = 0; j < c->joints(); ++j, ++count) {
        double sq = 0;
        for (int k = 0; k < 3; ++k) {
          // The third backward difference: x_t - 3 x_{t-1} + 3 x_{t-2} - x_{t-3}.
          const double d = static_cast<double>(joint(*c, t, j)[k]) - 3.0 * joint(*c, t - 1, j)[k] +
                           3.0 * joint(*c, t - 2, j)[k] - joint(*c, t - 3, j)[k];
          sq += d * d;
        }
        sum += std::sqrt(sq) * fps3;
      }
  }
  return count ? sum / static_cast<double>(count) : kNaN;
}

// ---------------------------------------------------------------- foot skating

FootContact floor_contact(const ClipSet& clips, const std::vector<int>& joints, std::size_t max_frames) {
  FootContact f;
  f.joints = joints;
  std::vector<std::vector<double>> heights(joints.size());
  each_sampled_frame(clips, max_frames, [&](const Clip& c, std::size_t t) {
    for (std::size_t i = 0; i < joints.size(); ++i) heights[i].push_back(joint(c, t, joints[i])[1]);
  });
  for (auto& h : heights) f.floor_m.push_back(percentile(std::move(h), 0.05));
  return f;
}

FootSkating foot_skating(const ClipSet& clips, const FootContact& contact) {
  std::size_t steps = 0, planted = 0, skating = 0;
  for (const Clip* c : clips.clips)
    for (std::size_t t = 1; t < c->frames(); ++t, ++steps) {
      bool on_floor = false, slides = false;
      for (std::size_t i = 0; i < contact.joints.size(); ++i) {
        const float* before = joint(*c, t - 1, contact.joints[i]);
        const float* now = joint(*c, t, contact.joints[i]);
        const double top = contact.floor_m[i] + contact.margin_m;
        if (before[1] > top || now[1] > top) continue;  // planted through the step, or not at all
        on_floor = true;
        const double horizontal = std::hypot(now[0] - before[0], now[2] - before[2]) * c->fps;
        slides = slides || horizontal > contact.slide_mps;
      }
      planted += on_floor;
      skating += slides;
    }
  FootSkating s;
  s.fraction = steps ? static_cast<double>(skating) / static_cast<double>(steps) : kNaN;
  s.contact_fraction = steps ? static_cast<double>(planted) / static_cast<double>(steps) : kNaN;
  return s;
}

// ---------------------------------------------------------------- diversity

std::optional<Diversity> diversity(const std::vector<ClipSet>& groups, double window_s) {
  Diversity d;
  d.window_s = window_s;
  WindowSeries series;
  double sum = 0;
  std::size_t frames = 0;
  for (const ClipSet& g : groups)
    for (std::size_t a = 0; a < g.clips.size(); ++a)
      for (std::size_t b = a + 1; b < g.clips.size(); ++b) {
        const Clip& x = *g.clips[a];
        const Clip& y = *g.clips[b];
        const std::size_t wf = window_frames(x.fps, window_s);
        const std::size_t n = std::min(x.frames(), y.frames());
        for (std::size_t t = 0; t < n; ++t, ++frames) {
          const double m = mean_joint_distance(x, t, y, t);
          sum += m;
          series.add(t / wf, m);
        }
        ++d.pairs;
      }
  if (d.pairs == 0) return std::nullopt;
  d.mean_m = frames ? sum / static_cast<double>(frames) : kNaN;
  d.over_time_m = series.means();
  return d;
}

// ---------------------------------------------------------------- novelty

namespace {

struct WindowRef {
  const Clip* clip;
  std::size_t start;
};

std::size_t sampled_frames(std::size_t window, std::size_t step) { return (window + step - 1) / step; }

// The window's root-relative poses, every frame_step-th frame, appended to out.
void append_window(const Clip& c, std::size_t start, std::size_t window, std::size_t step, std::vector<float>& out) {
  const int root = root_joint(c.skeleton);
  for (std::size_t f = 0; f < window; f += step) {
    const float* r = joint(c, start + f, static_cast<std::size_t>(root));
    for (std::size_t j = 0; j < c.joints(); ++j)
      for (int k = 0; k < 3; ++k) out.push_back(joint(c, start + f, j)[k] - r[k]);
  }
}

// Starts every `stride` frames in every clip long enough.
std::vector<WindowRef> window_starts(const ClipSet& set, std::size_t window, std::size_t stride) {
  std::vector<WindowRef> refs;
  for (const Clip* c : set.clips)
    for (std::size_t s = 0; s + window <= c->frames(); s += stride) refs.push_back({c, s});
  return refs;
}

// At most `max` of refs, evenly spread.
std::vector<WindowRef> spread(const std::vector<WindowRef>& refs, std::size_t max) {
  if (refs.size() <= max) return refs;
  std::vector<WindowRef> kept;
  for (std::size_t i = 0; i < max; ++i) kept.push_back(refs[i * refs.size() / max]);
  return kept;
}

// Squared distance of the query to its nearest window of the index
// (abandoning a window once it is farther than the best so far).
double nearest_squared(const NoveltyIndex& index, const float* query) {
  const std::size_t values = index.values;
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t w = 0; w < index.count(); ++w) {
    const float* ref = index.windows.data() + w * values;
    double sum = 0;
    for (std::size_t i = 0; i < values && sum < best; i += 3)
      for (std::size_t k = i; k < i + 3; ++k) sum += static_cast<double>(query[k] - ref[k]) * (query[k] - ref[k]);
    best = std::min(best, sum);
  }
  return best;
}

}  // namespace

NoveltyIndex novelty_index(const ClipSet& training, const NoveltyOptions& options) {
  NoveltyIndex index;
  index.options = options;
  if (training.empty()) return index;
  const Clip& first = *training.clips.front();
  index.window = window_frames(first.fps, options.window_s);
  index.values = sampled_frames(index.window, options.frame_step) * first.joints() * 3;
  std::size_t positions = 0;
  for (const Clip* c : training.clips) positions += c->frames() >= index.window ? c->frames() - index.window + 1 : 0;
  const std::size_t stride = std::max(options.reference_stride, (positions + options.max_reference - 1) /
                                                                    std::max<std::size_t>(1, options.max_reference));
  for (const WindowRef& r : spread(window_starts(training, index.window, stride), options.max_reference))
    append_window(*r.clip, r.start, index.window, options.frame_step, index.windows);
  return index;
}

std::optional<Novelty> novelty(const ClipSet& clips, const NoveltyIndex& index) {
  if (index.count() == 0 || clips.empty()) return std::nullopt;
  const std::size_t joints = skeleton_of(clips).size();
  if (sampled_frames(index.window, index.options.frame_step) * joints * 3 != index.values)
    throw std::invalid_argument("novelty: the clips are not on the index's skeleton");
  const auto queries = spread(window_starts(clips, index.window, index.window), index.options.max_queries);
  if (queries.empty()) return std::nullopt;
  const double points = static_cast<double>(index.values / 3);
  std::vector<double> nearest;
  std::vector<float> query;
  for (const WindowRef& q : queries) {
    query.clear();
    append_window(*q.clip, q.start, index.window, index.options.frame_step, query);
    nearest.push_back(std::sqrt(nearest_squared(index, query.data()) / points));
  }
  Novelty n;
  n.queries = nearest.size();
  double sum = 0;
  for (double d : nearest) sum += d;
  n.mean_m = sum / static_cast<double>(nearest.size());
  n.min_m = *std::min_element(nearest.begin(), nearest.end());
  n.median_m = percentile(std::move(nearest), 0.5);
  return n;
}

}  // namespace chor::eval
