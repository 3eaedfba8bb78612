// Deterministic random numbers for pre-processing: the same seed gives the same sequence on every
// platform, compiler and standard library (std::mt19937 is portable but the std distributions
// are not), so that features exported for training equal the features a server computes.
//
// SplitMix64 (Steele, Lea and Flood, "Fast splittable pseudorandom number generators", 2014) is
// small, fast and passes BigCrush; it is more than enough for picking start points and fill
// indices of farthest point sampling.
//
// Thread-safety: a SplitMix64 is a value; use one per thread.
#pragma once

#include <cstdint>
#include <string_view>

namespace sgalign {

class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t seed) : state_(seed) {}

  std::uint64_t Next();

  // Uniform integer in [0, n), unbiased (rejection of the short last interval). n must be > 0;
  // returns 0 when n == 0.
  std::uint64_t Below(std::uint64_t n);

 private:
  std::uint64_t state_;
};

// The seed of one object's sampling: a hash of (seed, scene id, object id), so that an object's
// samples do not depend on which other objects the scene holds or in which order they come.
std::uint64_t ObjectSamplingSeed(std::uint64_t seed, std::string_view scene_id,
                                 std::int32_t object_id);

// 64-bit FNV-1a of the bytes, the project's fingerprint for small texts (vocabulary files).
std::uint64_t Fnv1a64(std::string_view bytes);

}  // namespace sgalign
