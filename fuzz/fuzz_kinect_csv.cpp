// libFuzzer target: any bytes must parse or throw InputError, never crash or
// read out of bounds.
#include <cstddef>
#include <cstdint>
#include <string>

#include "common/errors.hpp"
#include "motion/kinect_csv.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const chor::Clip clip = chor::parse_kinect_csv(text, "fuzz.csv");
    // A clip that parses must be self-consistent.
    if (clip.frames() == 0 || clip.confidence.size() != clip.frames() * clip.joints()) __builtin_trap();
  } catch (const chor::InputError&) {
  }
  return 0;
}
