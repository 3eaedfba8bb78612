#include "sgalign/preprocess/deterministic_random.h"

namespace sgalign {
namespace {

// The SplitMix64 output function (a strong 64-bit mixer).
std::uint64_t Mix64(std::uint64_t z) {
  z = (z ^ (z >> 30U)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27U)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31U);
}

constexpr std::uint64_t kGoldenGamma = 0x9E3779B97F4A7C15ULL;

}  // namespace

std::uint64_t SplitMix64::Next() {
  state_ += kGoldenGamma;
  return Mix64(state_);
}

std::uint64_t SplitMix64::Below(std::uint64_t n) {
  if (n == 0) return 0;
  // Values below `threshold` would make the low residues more likely: draw again.
  const std::uint64_t threshold = (0 - n) % n;
  for (;;) {
    const std::uint64_t r = Next();
    if (r >= threshold) return r % n;
  }
}

std::uint64_t Fnv1a64(std::string_view bytes) {
  std::uint64_t h = 0xCBF29CE484222325ULL;
  for (const char c : bytes) {
    h ^= static_cast<std::uint8_t>(c);
    h *= 0x100000001B3ULL;
  }
  return h;
}

std::uint64_t ObjectSamplingSeed(std::uint64_t seed, std::string_view scene_id,
                                 std::int32_t object_id) {
  std::uint64_t h = Mix64(seed + kGoldenGamma);
  h = Mix64(h ^ Fnv1a64(scene_id));
  h = Mix64(h ^ static_cast<std::uint64_t>(static_cast<std::uint32_t>(object_id)));
  return h;
}

}  // namespace sgalign
