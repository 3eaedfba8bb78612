#include "sgalign/eval/bootstrap.h"

#include <algorithm>
#include <cmath>
#include <optional>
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

namespace {

// One group's sums on both sides: {value, weight} of the measured side and of the baseline.
using PairedGroup = std::array<double, 4>;

// The 2.5th and 97.5th percentiles of `statistic` over `resamples` resamples of the groups
// with replacement; resamples whose statistic is undefined (nullopt) are left out.
template <typename Statistic>
Interval PercentileInterval(const std::vector<PairedGroup>& groups, int resamples,
                            std::uint64_t seed, Statistic statistic) {
  if (groups.empty() || resamples <= 0) return {0.0, 0.0};
  std::mt19937_64 engine(seed);
  const std::uint64_t n = groups.size();
  std::vector<double> ratios;
  ratios.reserve(static_cast<std::size_t>(resamples));
  for (int r = 0; r < resamples; ++r) {
    PairedGroup sum{};
    for (std::uint64_t k = 0; k < n; ++k) {
      // The engine's output is fixed by the standard; the modulo's bias is below 1e-17 here.
      const PairedGroup& g = groups[static_cast<std::size_t>(engine() % n)];
      for (std::size_t i = 0; i < sum.size(); ++i) sum[i] += g[i];
    }
    if (const std::optional<double> v = statistic(sum)) ratios.push_back(*v);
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

}  // namespace

Interval GroupedSums::Bootstrap95(int resamples, std::uint64_t seed) const {
  std::vector<PairedGroup> groups;
  groups.reserve(sums_.size());
  for (const auto& [group, s] : sums_) groups.push_back({s[0], s[1], 0.0, 0.0});  // map order
  return PercentileInterval(groups, resamples, seed,
                            [](const PairedGroup& sum) -> std::optional<double> {
                              if (sum[1] <= 0.0) return std::nullopt;
                              return sum[0] / sum[1];
                            });
}

Interval GroupedSums::DifferenceBootstrap95(const GroupedSums& baseline, int resamples,
                                            std::uint64_t seed) const {
  std::map<std::string, PairedGroup> joined;
  for (const auto& [group, s] : sums_) {
    joined[group][0] = s[0];
    joined[group][1] = s[1];
  }
  for (const auto& [group, s] : baseline.sums_) {
    joined[group][2] = s[0];
    joined[group][3] = s[1];
  }
  std::vector<PairedGroup> groups;
  groups.reserve(joined.size());
  for (const auto& [group, g] : joined) groups.push_back(g);
  return PercentileInterval(groups, resamples, seed,
                            [](const PairedGroup& sum) -> std::optional<double> {
                              if (sum[1] <= 0.0 || sum[3] <= 0.0) return std::nullopt;
                              return sum[0] / sum[1] - sum[2] / sum[3];
                            });
}

}  // namespace sgalign
