// libFuzzer: the .safetensors reader (checkpoints from disk) must reject any
// input with an InputError, never crash or over-allocate; what it accepts must
// encode again and decode to the same tensors.
#include <cstdint>
#include <cstdlib>
#include <string>

#include "common/errors.hpp"
#include "common/safetensors.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  chor::SafeTensorsFile file;
  try {
    file = chor::decode_safetensors(bytes, "fuzz.safetensors");
  } catch (const chor::InputError&) {
    return 0;
  }
  for (const chor::SafeTensor& t : file.tensors) {
    if (t.dtype == "F32") chor::as_f32(t, "fuzz.safetensors");
    if (t.dtype == "F64") chor::as_f64(t, "fuzz.safetensors");
  }
  const std::string again = chor::encode_safetensors(file);
  if (chor::decode_safetensors(again, "again.safetensors") != file) std::abort();
  return 0;
}
