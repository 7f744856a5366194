// The settle steps of generation: filters each generated frame goes through,
// in order, after it is decoded and before the network reads it back, so its
// next step starts on the prime's skeleton and floor (Settings::hold_bones,
// rigid, plant_feet). Each keeps what it needs per stream; none allocates per frame.
#pragma once
#include <memory>
#include <vector>

#include "generate/settings.hpp"
#include "model/model.hpp"
#include "motion/clip.hpp"

namespace chor::generate {

class FrameFilter {
 public:
  virtual ~FrameFilter() = default;
  // Stream `stream`'s frame, [joints * 3] positions in metres, changed in place.
  virtual void apply(int stream, float* frame) = 0;
};

// The filters `settings` asks for, in the order they run: hold bones (to the
// prime's median bone lengths), rigid (onto the skeleton's rest shape at the
// prime's bone lengths, the model's stiff joints or else the prime's), plant
// feet (on the floor under the prime's). Each stream's frame before is the
// prime's last. None for a rotations model: its frames are decoded on the
// prime's body already (and its feet are not planted). For a grounded model
// they run inside one filter that then moves the frame up or down until its
// lowest foot is where it was sampled, and plant feet does not lift it.
std::vector<std::unique_ptr<FrameFilter>> settle_filters(const model::Model& model, const Clip& prime,
                                                         const Settings& settings, int streams);

}  // namespace chor::generate
