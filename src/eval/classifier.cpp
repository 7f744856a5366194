// The classifier two-sample test: window features, logistic regression, k folds.
#include "eval/classifier.hpp"

#include <cblas.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <utility>

#include "common/splitmix.hpp"
#include "model/partner_encoding.hpp"
#include "motion/coordinates.hpp"
#include "motion/foot_plant.hpp"

namespace chor::eval {

namespace {

struct Moments {
  double sum = 0, squares = 0;
  std::size_t n = 0;
  void add(double v) {
    sum += v;
    squares += v * v;
    ++n;
  }
  double mean() const { return n ? sum / static_cast<double>(n) : 0.0; }
  double spread() const { return n ? std::sqrt(std::max(0.0, squares / static_cast<double>(n) - mean() * mean())) : 0.0; }
  void put(std::vector<double>& out) const {
    out.push_back(mean());
    out.push_back(spread());
  }
};

struct Window {
  const Clip& clip;
  std::size_t start, frames;
  int root;
  std::optional<std::pair<int, int>> hips;
  std::vector<int> feet;  // foot_joints_or_all
  const float* at(std::size_t t, int joint) const { return clip.frame(start + t) + 3 * joint; }
};

void pose_features(const Window& w, std::vector<double>& out) {
  for (std::size_t j = 0; j < w.clip.joints(); ++j)
    for (int axis = 0; axis < 3; ++axis) {
      Moments m;
      for (std::size_t t = 0; t < w.frames; ++t)
        m.add(w.at(t, static_cast<int>(j))[axis] - w.at(t, w.root)[axis]);
      m.put(out);
    }
}

// Per joint, the moments of the `order`-th backward difference's magnitude times fps^order.
void derivative_features(const Window& w, int order, std::vector<double>& out) {
  static constexpr double kCoefficients[3][4] = {{1, -1, 0, 0}, {1, -2, 1, 0}, {1, -3, 3, -1}};
  const double scale = std::pow(w.clip.fps, order);
  const double* c = kCoefficients[order - 1];
  for (std::size_t j = 0; j < w.clip.joints(); ++j) {
    Moments m;
    for (std::size_t t = static_cast<std::size_t>(order); t < w.frames; ++t) {
      double d[3] = {0, 0, 0};
      for (int i = 0; i <= order; ++i)
        for (int axis = 0; axis < 3; ++axis) d[axis] += c[i] * w.at(t - i, static_cast<int>(j))[axis];
      m.add(std::hypot(d[0], d[1], d[2]) * scale);
    }
    m.put(out);
  }
}

double hip_yaw(const Window& w, std::size_t t) {
  const float *l = w.at(t, w.hips->first), *r = w.at(t, w.hips->second);
  return std::atan2(r[2] - l[2], r[0] - l[0]);
}

void root_features(const Window& w, std::vector<double>& out) {
  Moments height, speed, turning, feet;
  double lowest = INFINITY;
  for (std::size_t t = 0; t < w.frames; ++t) {
    height.add(w.at(t, w.root)[1]);
    double low = INFINITY;
    for (int j : w.feet) low = std::min(low, static_cast<double>(w.at(t, j)[1]));
    feet.add(low);
    lowest = std::min(lowest, low);
    if (t == 0) continue;
    const float *now = w.at(t, w.root), *before = w.at(t - 1, w.root);
    speed.add(std::hypot(now[0] - before[0], now[2] - before[2]) * w.clip.fps);
    if (!w.hips) continue;
    double turn = hip_yaw(w, t) - hip_yaw(w, t - 1);
    turn = std::remainder(turn, 2 * M_PI);
    turning.add(std::abs(turn) * w.clip.fps);
  }
  height.put(out);
  speed.put(out);
  if (w.hips) turning.put(out);
  out.push_back(lowest);  // where the feet come down to: the floor the window stands on
  out.push_back(feet.mean());
}

// `keep` of 0..n-1, chosen with the seed (splitmix64: the same everywhere), in increasing order (so the folds stay
// blocks of time).
std::vector<std::size_t> subsample(std::size_t n, std::size_t keep, std::uint64_t seed) {
  std::vector<std::size_t> all(n);
  std::iota(all.begin(), all.end(), 0);
  std::uint64_t state = seed;
  for (std::size_t i = 0; i < keep && i + 1 < n; ++i) std::swap(all[i], all[i + splitmix64(state) % (n - i)]);
  all.resize(std::min(keep, n));
  std::sort(all.begin(), all.end());
  return all;
}

}  // namespace

const char* feature_group_name(FeatureGroup g) {
  static constexpr const char* kNames[] = {"pose", "speed", "acceleration", "jerk", "root_path"};
  return kNames[static_cast<int>(g)];
}

ClassifierWindows classifier_windows(const ClipSet& clips, const ClassifierOptions& o) {
  ClassifierWindows f;
  std::vector<double> row;
  for (const Clip* c : clips.clips) {
    const std::size_t frames = std::max<std::size_t>(4, window_frames(c->fps, o.window_s));
    const std::size_t hop = window_frames(c->fps, o.hop_s);
    const Window first{*c, 0, frames, root_joint(c->skeleton), model::hip_joints(c->skeleton),
                       foot_joints_or_all(c->skeleton)};
    for (std::size_t start = 0; start + frames <= c->frames(); start += hop) {
      Window w = first;
      w.start = start;
      row.clear();
      std::array<std::size_t, kFeatureGroups + 1> ends{};
      pose_features(w, row);
      ends[1] = row.size();
      for (int order = 1; order <= 3; ++order) {
        derivative_features(w, order, row);
        ends[order + 1] = row.size();
      }
      root_features(w, row);
      ends[kFeatureGroups] = row.size();
      if (f.dims == 0) {
        f.dims = row.size();
        for (std::size_t g = 0; g < kFeatureGroups; ++g)
          for (std::size_t k = ends[g]; k < ends[g + 1]; ++k) f.groups[g].push_back(k);
      }
      f.rows.insert(f.rows.end(), row.begin(), row.end());
    }
  }
  return f;
}

namespace {

// Rows of x (n, dims), the chosen columns standardized by the training rows' moments, and a column of ones last.
struct Design {
  std::vector<double> train, test;
  std::vector<int> y_train, y_test;
  int d = 0;  // columns, the ones included
};

Design design(const std::vector<double>& x, std::size_t dims, const std::vector<int>& y,
              const std::vector<std::size_t>& columns, const std::vector<int>& fold, int held_out) {
  std::vector<std::size_t> kept;
  std::vector<double> mean, spread;
  for (std::size_t c : columns) {
    Moments m;
    for (std::size_t i = 0; i < y.size(); ++i)
      if (fold[i] != held_out) m.add(x[i * dims + c]);
    if (m.spread() <= 1e-9 * std::max(1.0, std::abs(m.mean()))) continue;  // constant: nothing to learn from
    kept.push_back(c);
    mean.push_back(m.mean());
    spread.push_back(m.spread());
  }
  Design d;
  d.d = static_cast<int>(kept.size()) + 1;
  for (std::size_t i = 0; i < y.size(); ++i) {
    std::vector<double>& rows = fold[i] == held_out ? d.test : d.train;
    for (std::size_t k = 0; k < kept.size(); ++k) rows.push_back((x[i * dims + kept[k]] - mean[k]) / spread[k]);
    rows.push_back(1.0);
    (fold[i] == held_out ? d.y_test : d.y_train).push_back(y[i]);
  }
  return d;
}

// The largest eigenvalue of X^T X / n, by power iteration.
double curvature(const std::vector<double>& x, int n, int d) {
  std::vector<double> v(static_cast<std::size_t>(d), 1.0 / std::sqrt(d)), xv(static_cast<std::size_t>(n)), w(v);
  double lambda = 1;
  for (int it = 0; it < 30; ++it) {
    cblas_dgemv(CblasRowMajor, CblasNoTrans, n, d, 1.0, x.data(), d, v.data(), 1, 0.0, xv.data(), 1);
    cblas_dgemv(CblasRowMajor, CblasTrans, n, d, 1.0 / n, x.data(), d, xv.data(), 1, 0.0, w.data(), 1);
    lambda = cblas_dnrm2(d, w.data(), 1);
    if (!(lambda > 0)) return 1;
    for (int k = 0; k < d; ++k) v[k] = w[k] / lambda;
  }
  return lambda;
}

// Weights (the bias last, unpenalized) minimizing the mean log loss + (l2 / 2) |w|^2: Nesterov's accelerated gradient.
std::vector<double> fit(const Design& s, const ClassifierOptions& o) {
  const int n = static_cast<int>(s.y_train.size()), d = s.d;
  const double step = 1.0 / (0.25 * curvature(s.train, n, d) * 1.05 + o.l2);
  std::vector<double> w(d, 0.0), ahead(w), next(w), z(n), g(d);
  for (int it = 0; it < o.iterations; ++it) {
    cblas_dgemv(CblasRowMajor, CblasNoTrans, n, d, 1.0, s.train.data(), d, ahead.data(), 1, 0.0, z.data(), 1);
    for (int i = 0; i < n; ++i) z[i] = 1.0 / (1.0 + std::exp(-z[i])) - s.y_train[i];
    cblas_dgemv(CblasRowMajor, CblasTrans, n, d, 1.0 / n, s.train.data(), d, z.data(), 1, 0.0, g.data(), 1);
    for (int k = 0; k < d; ++k) next[k] = ahead[k] - step * (g[k] + (k + 1 < d ? o.l2 * ahead[k] : 0.0));
    const double momentum = static_cast<double>(it) / (it + 3);
    for (int k = 0; k < d; ++k) ahead[k] = next[k] + momentum * (next[k] - w[k]);
    w.swap(next);
  }
  return w;
}

std::size_t correct(const Design& s, const std::vector<double>& w) {
  std::size_t right = 0;
  for (std::size_t i = 0; i < s.y_test.size(); ++i) {
    const double z = cblas_ddot(s.d, s.test.data() + i * s.d, 1, w.data(), 1);
    right += (z > 0 ? 1 : 0) == s.y_test[i];
  }
  return right;
}

}  // namespace

double cross_validated_accuracy(const std::vector<double>& x, std::size_t dims, const std::vector<int>& y,
                                const std::vector<std::size_t>& columns, const ClassifierOptions& o) {
  // Folds are blocks of consecutive rows within each class: overlapping windows of one stretch of
  // dance stay on one side, and a set tested against itself holds each window's twin in the same fold.
  std::vector<int> fold(y.size());
  for (int label = 0; label < 2; ++label) {
    const auto count = static_cast<std::size_t>(std::count(y.begin(), y.end(), label));
    std::size_t seen = 0;
    if (count == 0) throw std::invalid_argument("cross_validated_accuracy: needs rows of both labels");
    for (std::size_t i = 0; i < y.size(); ++i)
      if (y[i] == label) fold[i] = static_cast<int>(seen++ * static_cast<std::size_t>(o.folds) / count);
  }
  std::size_t right = 0;
  for (int f = 0; f < o.folds; ++f) {
    const Design s = design(x, dims, y, columns, fold, f);
    if (s.y_test.empty() || s.y_train.empty()) continue;
    right += correct(s, fit(s, o));
  }
  return static_cast<double>(right) / static_cast<double>(y.size());
}

std::optional<TwoSampleTest> two_sample_test(const ClipSet& a, const ClipSet& b, const ClassifierOptions& o) {
  const ClassifierWindows fa = classifier_windows(a, o), fb = classifier_windows(b, o);
  TwoSampleTest t;
  t.windows_a = fa.windows();
  t.windows_b = fb.windows();
  t.windows = std::min({t.windows_a, t.windows_b, o.max_windows});
  if (t.windows < static_cast<std::size_t>(std::max(2, o.folds)) || fa.dims != fb.dims) return std::nullopt;
  std::vector<double> x;
  std::vector<int> y;
  for (int label = 0; label < 2; ++label) {
    const ClassifierWindows& f = label ? fb : fa;
    for (std::size_t i : subsample(f.windows(), t.windows, o.seed + static_cast<std::uint64_t>(label))) {
      x.insert(x.end(), f.rows.begin() + static_cast<long>(i * f.dims), f.rows.begin() + static_cast<long>((i + 1) * f.dims));
      y.push_back(label);
    }
  }
  std::vector<std::size_t> all;
  for (const auto& g : fa.groups) all.insert(all.end(), g.begin(), g.end());
  t.accuracy = cross_validated_accuracy(x, fa.dims, y, all, o);
  for (std::size_t g = 0; g < kFeatureGroups; ++g)
    t.group_accuracy[g] = cross_validated_accuracy(x, fa.dims, y, fa.groups[g], o);
  return t;
}

nlohmann::json to_json(const TwoSampleTest& t) {
  auto number = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
  nlohmann::json groups = nlohmann::json::object();
  for (std::size_t g = 0; g < kFeatureGroups; ++g)
    groups[feature_group_name(static_cast<FeatureGroup>(g))] = number(t.group_accuracy[g]);
  return {{"windows", t.windows}, {"windows_a", t.windows_a}, {"windows_b", t.windows_b},
          {"accuracy", number(t.accuracy)}, {"groups", groups}};
}

nlohmann::json to_json(const ClassifierOptions& o) {
  return {{"window_s", o.window_s}, {"hop_s", o.hop_s},           {"folds", o.folds},
          {"seed", o.seed},         {"l2", o.l2},                 {"iterations", o.iterations},
          {"max_windows", o.max_windows}};
}

}  // namespace chor::eval
