#include "motion/pose.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "motion/bones.hpp"

namespace chor {

namespace {

// A bone or a direction shorter than this (metres) points nowhere.
constexpr double kMinLength = 1e-6;

Vec3 minus(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Vec3 plus(const Vec3& a, const Vec3& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
Vec3 times(const Vec3& a, double s) { return {a[0] * s, a[1] * s, a[2] * s}; }
double length(const Vec3& a) { return std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]); }

Vec3 position(const float* frame, std::size_t joint) {
  return {frame[joint * 3], frame[joint * 3 + 1], frame[joint * 3 + 2]};
}

// std / median of positive lengths; infinite when the median is no length.
double relative_spread(const std::vector<double>& d) {
  double mean = 0, var = 0;
  for (double v : d) mean += v / static_cast<double>(d.size());
  for (double v : d) var += (v - mean) * (v - mean) / static_cast<double>(d.size());
  std::vector<double> sorted = d;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  const double median = sorted[sorted.size() / 2];
  return median > kMinLength ? std::sqrt(var) / median : std::numeric_limits<double>::infinity();
}

}  // namespace

std::vector<std::vector<int>> children_of(const Skeleton& s) {
  std::vector<std::vector<int>> children(s.size());
  for (std::size_t j = 0; j < s.size(); ++j)
    if (s.parents[j] >= 0) children[s.parents[j]].push_back(static_cast<int>(j));
  return children;
}

std::vector<int> depth_first_order(const Skeleton& s, const std::vector<std::vector<int>>& children) {
  std::vector<int> order, stack;
  for (std::size_t j = 0; j < s.size(); ++j)
    if (s.parents[j] < 0) stack.push_back(static_cast<int>(j));
  while (!stack.empty()) {
    const int j = stack.back();
    stack.pop_back();
    order.push_back(j);
    for (auto c = children[j].rbegin(); c != children[j].rend(); ++c) stack.push_back(*c);
  }
  return order;
}

std::vector<Vec3> rest_offsets_for(const Clip& clip) {
  const Skeleton& s = clip.skeleton;
  if (!s.rest_offsets.empty()) return s.rest_offsets;
  std::vector<Vec3> offsets(s.size(), Vec3{0, 0, 0});
  if (clip.frames() == 0) return offsets;
  for (std::size_t j = 0; j < s.size(); ++j) {
    if (s.parents[j] < 0) continue;
    double total = 0;
    for (std::size_t t = 0; t < clip.frames(); ++t)
      total += length(minus(position(clip.frame(t), j), position(clip.frame(t), s.parents[j])));
    const double mean = total / static_cast<double>(clip.frames());
    const Vec3 first = minus(position(clip.frame(0), j), position(clip.frame(0), s.parents[j]));
    const double l = length(first);
    offsets[j] = l > kMinLength ? times(first, mean / l) : Vec3{0, mean, 0};
  }
  return offsets;
}

std::vector<Vec3> rest_offsets_at_clip_lengths(const Clip& clip) {
  return rest_offsets_at_lengths(clip.skeleton, rest_offsets_for(clip), median_bone_lengths(clip));
}

std::vector<Vec3> rest_offsets_at_lengths(const Skeleton& s, std::vector<Vec3> rest, const std::vector<double>& lengths) {
  for (std::size_t j = 0; j < rest.size(); ++j) {
    if (s.parents[j] < 0) continue;
    const double l = length(rest[j]);
    rest[j] = l > kMinLength ? times(rest[j], lengths[j] / l) : Vec3{0, lengths[j], 0};
  }
  return rest;
}

std::vector<bool> stiff_joints(const Clip& clip, double max_spread, std::size_t min_frames) {
  return stiff_joints(std::vector<const Clip*>{&clip}, max_spread, min_frames);
}

std::vector<bool> stiff_joints(const std::vector<const Clip*>& clips, double max_spread, std::size_t min_frames) {
  if (clips.empty()) return {};
  const Skeleton& s = clips.front()->skeleton;
  std::vector<bool> stiff(s.size(), false);
  std::size_t frames = 0;
  for (const Clip* clip : clips) frames += clip->frames();
  if (frames < std::max<std::size_t>(min_frames, 2)) return stiff;
  const std::vector<std::vector<int>> children = children_of(s);
  std::vector<double> d;
  d.reserve(frames);
  for (std::size_t j = 0; j < s.size(); ++j) {
    const int p = s.parents[j];
    if (p < 0 || children[j].empty()) continue;
    bool straight = true;
    for (int c : children[j]) {
      d.clear();
      for (const Clip* clip : clips)
        for (std::size_t t = 0; t < clip->frames(); ++t)
          d.push_back(length(minus(position(clip->frame(t), c), position(clip->frame(t), p))));
      straight = straight && relative_spread(d) <= max_spread;
    }
    stiff[j] = straight;
  }
  return stiff;
}

PoseSolver::PoseSolver(const Skeleton& s, std::vector<Vec3> rest, std::vector<bool> stiff)
    : skeleton_(s), rest_(std::move(rest)), stiff_(std::move(stiff)), children_(children_of(s)),
      order_(depth_first_order(s, children_)), world_(s.size()), solved_(s.size()) {
  if (stiff_.empty()) stiff_.assign(s.size(), false);
  if (stiff_.size() != s.size()) throw std::invalid_argument("PoseSolver: one stiff flag a joint");
}

void PoseSolver::solve(const float* frame) {
  for (int j : order_) {
    const int p = skeleton_.parents[j];
    const Mat3& parent_world = p < 0 ? kIdentity3 : world_[p];
    solved_[j] = p < 0 ? position(frame, j) : plus(solved_[p], rotate(world_[p], rest_[j]));
    // A stiff joint turns with its parent, which was fitted to its children.
    world_[j] = p >= 0 && stiff_[j] ? world_[p] : fit(j, parent_world, frame);
  }
}

Mat3 PoseSolver::local_rotation(int j) const {
  const int p = skeleton_.parents[j];
  return p < 0 ? world_[j] : multiply(transpose(world_[p]), world_[j]);
}

void PoseSolver::solved_frame(float* frame) const {
  for (std::size_t j = 0; j < solved_.size(); ++j)
    for (int a = 0; a < 3; ++a) frame[3 * j + a] = static_cast<float>(solved_[j][a]);
}

// The rest direction from `joint` to `child` (reached through `through`, the
// rest offset of the stiff joints between them) against where the frame has
// the child; a stiff child brings its own children in as well.
void PoseSolver::add_pairs(int j, int c, const Vec3& through, const float* frame) {
  const Vec3 a = plus(through, rest_[c]);
  const Vec3 b = minus(position(frame, c), solved_[j]);
  const double la = length(a), lb = length(b);
  if (la > kMinLength && lb > kMinLength) pairs_.push_back({times(a, 1 / la), times(b, 1 / lb), la * la});
  if (stiff_[c])
    for (int g : children_[c]) add_pairs(j, g, a, frame);
}

// The joint's world rotation: the smallest turn from its parent's that points
// its one bone, or the best fit for several bones; its parent's for none.
Mat3 PoseSolver::fit(int j, const Mat3& parent_world, const float* frame) {
  pairs_.clear();
  for (int c : children_[j]) add_pairs(j, c, Vec3{0, 0, 0}, frame);
  if (pairs_.empty()) return parent_world;
  if (pairs_.size() == 1) return multiply(rotation_between(rotate(parent_world, pairs_[0].a), pairs_[0].b), parent_world);
  return best_fit_rotation(pairs_, parent_world);
}

void forward_kinematics(const Skeleton& s, const std::vector<Vec3>& rest, const std::vector<int>& order,
                        const std::vector<Mat3>& local, const Vec3& root, float* positions) {
  thread_local std::vector<Mat3> world;
  thread_local std::vector<Vec3> at;
  world.resize(s.size());
  at.resize(s.size());
  for (int j : order) {
    const int p = s.parents[j];
    world[j] = p < 0 ? local[j] : multiply(world[p], local[j]);
    at[j] = p < 0 ? root : plus(at[p], rotate(world[p], rest[j]));
    for (int a = 0; a < 3; ++a) positions[3 * j + a] = static_cast<float>(at[j][a]);
  }
}

}  // namespace chor
