#include "sgalign/eval/bootstrap.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

namespace sgalign {

void GroupedSums::Add(const std::string& group, double value, double weight) {
  auto& s = sums_[group];
  s[0] += value;
  s[1] += weight;
}

void GroupedSums::Merge(const GroupedSums& other) {
  for (const auto& [group, s] : other.sums_) {
    auto& mine = sums_[group];
    mine[0] += s[0];
    mine[1] += s[1];
  }
}

double GroupedSums::Ratio() const {
  double value = 0.0;
  double weight = 0.0;
  for (const auto& [group, s] : sums_) {
    value += s[0];
    weight += s[1];
  }
  return weight > 0.0 ? value / weight : 0.0;
}

Interval GroupedSums::Bootstrap95(int resamples, std::uint64_t seed) const {
  if (sums_.empty() || resamples <= 0) return {0.0, 0.0};
  std::vector<std::array<double, 2>> groups;
  groups.reserve(sums_.size());
  for (const auto& [group, s] : sums_) groups.push_back(s);  // map order: deterministic
  std::mt19937_64 engine(seed);
  const std::uint64_t n = groups.size();
  std::vector<double> ratios;
  ratios.reserve(static_cast<std::size_t>(resamples));
  for (int r = 0; r < resamples; ++r) {
    double value = 0.0;
    double weight = 0.0;
    for (std::uint64_t k = 0; k < n; ++k) {
      // The engine's output is fixed by the standard; the modulo's bias is below 1e-17 here.
      const auto& g = groups[static_cast<std::size_t>(engine() % n)];
      value += g[0];
      weight += g[1];
    }
    if (weight > 0.0) ratios.push_back(value / weight);
  }
  if (ratios.empty()) return {0.0, 0.0};
  std::sort(ratios.begin(), ratios.end());
  const auto at = [&ratios](double q) {
    const double pos = q * static_cast<double>(ratios.size() - 1);
    const auto lo = static_cast<std::size_t>(std::floor(pos));
    const std::size_t hi = std::min(lo + 1, ratios.size() - 1);
    const double f = pos - static_cast<double>(lo);
    return ratios[lo] * (1.0 - f) + ratios[hi] * f;
  };
  return {at(0.025), at(0.975)};
}

}  // namespace sgalign
