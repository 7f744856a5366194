#include "generate/frame_filters.hpp"

#include <algorithm>
#include <cstddef>

#include "motion/bones.hpp"
#include "motion/foot_plant.hpp"
#include "motion/pose.hpp"

namespace chor::generate {

namespace {

// Each stream's frame before, the prime's last to start with.
class PreviousFrames {
 public:
  PreviousFrames(const Clip& prime, int streams) : values_(prime.joints() * 3) {
    const float* last = prime.frame(prime.frames() - 1);
    for (int k = 0; k < streams; ++k) frames_.insert(frames_.end(), last, last + values_);
  }
  float* of(int stream) { return frames_.data() + static_cast<std::size_t>(stream) * values_; }
  // Stream `stream`'s frame before becomes `frame`.
  void keep(int stream, const float* frame) { std::copy(frame, frame + values_, of(stream)); }

 private:
  std::size_t values_;
  std::vector<float> frames_;  // [streams, values]
};

// Every bone held to the prime's median length, from the frame before.
class HoldBones final : public FrameFilter {
 public:
  HoldBones(const model::Model& model, const Clip& prime, int streams)
      : bones_(model.skeleton, median_bone_lengths(prime)), held_(prime, streams) {}
  void apply(int stream, float* frame) override {
    bones_.hold(frame, held_.of(stream));
    held_.keep(stream, frame);
  }

 private:
  BoneHolder bones_;
  PreviousFrames held_;  // the frames before, held to the bones
};

// The frame solved onto the rigid body: neither bones nor pelvis and shoulders stretch.
class Rigid final : public FrameFilter {
 public:
  Rigid(const model::Model& model, const Clip& prime)
      : rigid_(model.skeleton, rest_offsets_at_clip_lengths(prime),
               model.stiff_joints.empty() ? stiff_joints(prime) : model.stiff_joints) {}
  void apply(int, float* frame) override {
    rigid_.solve(frame);
    rigid_.solved_frame(frame);
  }

 private:
  PoseSolver rigid_;
};

// Feet that stay on the floor from one frame to the next kept where they stood.
class PlantFeet final : public FrameFilter {
 public:
  PlantFeet(const Clip& prime, int streams, bool lift)
      : plants_(static_cast<std::size_t>(streams), FootPlant(prime, 150, FootPlant::kFloorMargin, lift)),
        planted_(prime, streams) {}
  void apply(int stream, float* frame) override {
    plants_[static_cast<std::size_t>(stream)].plant(planted_.of(stream), frame);
    planted_.keep(stream, frame);
  }

 private:
  std::vector<FootPlant> plants_;  // per stream: its feet and the floor under them
  PreviousFrames planted_;         // the frames before, as the network read them
};

// A grounded model's frame leaves the filters with its lowest foot where it
// was sampled: the rigid projection re-poses the legs from the root and plant
// feet's lift raised the body onto its prime's floor, and both left the feet
// of a grounded model floating (a foot on the floor in 9-11 % of frames,
// against 69 % unfiltered). The whole frame moves up or down, so the pose,
// bones and the planted feet's places on the floor hold. Plant feet runs
// inside it without its lift (which, undone after it, left feet on the floor
// unplanted: 15 % skating).
class KeepSampledGround final : public FrameFilter {
 public:
  KeepSampledGround(const Skeleton& skeleton, std::vector<std::unique_ptr<FrameFilter>> inner)
      : feet_(foot_joints_or_all(skeleton)), joints_(skeleton.size()), inner_(std::move(inner)) {}
  void apply(int stream, float* frame) override {
    const float sampled = lowest(frame);
    for (const auto& filter : inner_) filter->apply(stream, frame);
    const float shift = sampled - lowest(frame);
    for (std::size_t j = 0; j < joints_; ++j) frame[3 * j + 1] += shift;
  }

 private:
  float lowest(const float* frame) const {
    float low = frame[3 * feet_[0] + 1];
    for (int j : feet_) low = std::min(low, frame[3 * j + 1]);
    return low;
  }
  std::vector<int> feet_;
  std::size_t joints_;
  std::vector<std::unique_ptr<FrameFilter>> inner_;
};

}  // namespace

std::vector<std::unique_ptr<FrameFilter>> settle_filters(const model::Model& model, const Clip& prime,
                                                         const Settings& settings, int streams) {
  std::vector<std::unique_ptr<FrameFilter>> filters;
  if (model.coords == Coordinates::Rotations) return filters;
  if (settings.hold_bones) filters.push_back(std::make_unique<HoldBones>(model, prime, streams));
  if (settings.rigid) filters.push_back(std::make_unique<Rigid>(model, prime));
  const bool grounded = model.coords == Coordinates::Grounded;
  if (settings.plant_feet) filters.push_back(std::make_unique<PlantFeet>(prime, streams, !grounded));
  if (!grounded || filters.empty()) return filters;
  std::vector<std::unique_ptr<FrameFilter>> inner = std::move(filters);
  filters.clear();
  filters.push_back(std::make_unique<KeepSampledGround>(model.skeleton, std::move(inner)));
  return filters;
}

}  // namespace chor::generate
