// splitmix64 (Steele, Lea and Flood, 2014): a tiny, fully specified generator,
// so that a corpus split, a classifier's folds and a variation's seed are the
// same on every platform and standard library (std::shuffle is not).
#pragma once
#include <cstdint>

namespace chor {

// The golden ratio's 64 bits: the step of splitmix64's state.
constexpr std::uint64_t kSplitmixGamma = 0x9e3779b97f4a7c15ull;

// splitmix64's finalizer: nearby inputs give unrelated outputs.
constexpr std::uint64_t splitmix64_mix(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

// The next number of the generator whose state is `state` (which it advances).
constexpr std::uint64_t splitmix64(std::uint64_t& state) { return splitmix64_mix(state += kSplitmixGamma); }

}  // namespace chor
