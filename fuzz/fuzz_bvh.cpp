// libFuzzer: the BVH reader and forward kinematics must reject any input with
// an InputError, never crash, hang or read out of bounds.
#include <cstdint>
#include <string>

#include "common/errors.hpp"
#include "motion/bvh.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const chor::BvhFile bvh = chor::parse_bvh(text, "fuzz.bvh");
    chor::bvh_to_clip(bvh, {}, "fuzz.bvh").validate();
  } catch (const chor::InputError&) {
  }
  return 0;
}
