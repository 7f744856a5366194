// FNV-1a, 64-bit: a fast, stable hash of bytes. Ranks of a job compare what
// they hold by it, and sessions name the weights a part was made with.
#pragma once
#include <cstddef>
#include <cstdint>

namespace chor {

constexpr std::uint64_t kFnv1aOffset = 0xcbf29ce484222325ull;
constexpr std::uint64_t kFnv1aPrime = 0x100000001b3ull;

// The hash of `bytes` bytes at `data`, continuing from `h` (chain calls to hash several buffers).
inline std::uint64_t fnv1a(const void* data, std::size_t bytes, std::uint64_t h = kFnv1aOffset) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < bytes; ++i) h = (h ^ p[i]) * kFnv1aPrime;
  return h;
}

}  // namespace chor
