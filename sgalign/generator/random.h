// Deterministic random numbers for the benchmark generator.
//
// The same seed gives the same sequence on every platform, compiler and standard library: the
// engine is xoshiro256** (Blackman and Vigna, 2018) seeded through SplitMix64, and every
// conversion (uniform real, normal, integer range, shuffle) is written here, because the
// distributions of <random> are implementation-defined. The generator derives one independent
// stream per room, scan and purpose with DeriveSeed(), so output does not depend on threading.
//
// Thread-safety: an Rng is a value; give each thread its own.
#pragma once

#include <array>
#include <cstdint>
#include <initializer_list>
#include <span>
#include <string_view>
#include <utility>
#include <vector>

namespace sgalign::generator {

// A 64-bit seed for one purpose: a SplitMix64 mix of the base seed and the parts, in order.
std::uint64_t DeriveSeed(std::uint64_t base, std::initializer_list<std::uint64_t> parts);
// A stable 64-bit hash of a name (FNV-1a), to derive streams from ids such as scan ids.
std::uint64_t NameHash(std::string_view name);

class Rng {
 public:
  explicit Rng(std::uint64_t seed);

  std::uint64_t NextU64();
  // Uniform in [0, 1) with 53 random bits.
  double Uniform();
  // Uniform in [lo, hi).
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  float UniformF(float lo, float hi) { return static_cast<float>(Uniform(lo, hi)); }
  // Uniform integer in [lo, hi] (inclusive), unbiased. Requires lo <= hi.
  int UniformInt(int lo, int hi);
  // Uniform index in [0, n). Requires n > 0.
  std::size_t Index(std::size_t n);
  bool Bernoulli(double p) { return Uniform() < p; }
  // Standard normal (Marsaglia polar method; the spare value is kept).
  double Normal();
  double Normal(double mean, double stddev) { return mean + stddev * Normal(); }
  // Index drawn with probability proportional to weights (non-negative, not all zero).
  std::size_t Weighted(std::span<const double> weights);
  // Rounds x up or down at random so that the expectation is x (x >= 0).
  int StochasticRound(double x);
  // Poisson-distributed count with the given mean (Knuth for small means, normal above 30).
  int Poisson(double mean);

  template <typename T>
  void Shuffle(std::vector<T>& items) {
    for (std::size_t i = items.size(); i > 1; --i) {
      std::size_t j = Index(i);
      std::swap(items[i - 1], items[j]);
    }
  }
  template <typename T>
  const T& Pick(const std::vector<T>& items) {
    return items[Index(items.size())];
  }

 private:
  std::array<std::uint64_t, 4> s_{};
  bool has_spare_ = false;
  double spare_ = 0.0;
};

// k distinct indices of [0, n) in increasing order (partial Fisher-Yates). k is clamped to n.
std::vector<std::size_t> SampleWithoutReplacement(Rng& rng, std::size_t n, std::size_t k);

}  // namespace sgalign::generator
