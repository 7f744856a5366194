// libFuzzer: the .npy reader (corpora and clips from disk) must reject any
// input with an InputError, never crash or over-allocate.
#include <cstdint>
#include <string>

#include "common/errors.hpp"
#include "common/npy.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  try {
    chor::decode_npy_f32(bytes, "fuzz.npy");
  } catch (const chor::InputError&) {
  }
  try {
    chor::decode_npy_u8(bytes, "fuzz.npy");
  } catch (const chor::InputError&) {
  }
  return 0;
}
