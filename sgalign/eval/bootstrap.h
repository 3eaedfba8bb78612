// Confidence intervals by room: a figure of the report (MRR, Hits@1, registration recall) is a
// ratio of sums over anchors or pairs, and pairs of one room are not independent (same objects,
// same layout). The 95 % interval resamples rooms with replacement and takes the 2.5th and
// 97.5th percentiles of the ratio over the resamples (a percentile bootstrap by cluster).
//
// GroupedSums is not thread-safe; use one per thread and Merge(). The resampling is seeded, so
// a report is reproducible byte for byte.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <string>

namespace sgalign {

// [lo, hi]; both 0 when there is nothing to resample.
using Interval = std::array<double, 2>;

class GroupedSums {
 public:
  // One observation of `group`: value / weight pooled (e.g. a reciprocal rank and 1).
  void Add(const std::string& group, double value, double weight = 1.0);
  void Merge(const GroupedSums& other);

  std::size_t groups() const { return sums_.size(); }
  // group -> {sum of values, sum of weights}, for reports that others compare pair by group.
  const std::map<std::string, std::array<double, 2>>& sums() const { return sums_; }
  double Ratio() const;  // sum of values / sum of weights over every group (0 when empty)
  // The percentile interval of Ratio() over `resamples` resamples of the groups.
  Interval Bootstrap95(int resamples = 2000, std::uint64_t seed = 20261223) const;
  // The percentile interval of Ratio() - baseline.Ratio() when both were measured on the same
  // groups (a paired bootstrap: every resample draws the same groups for both, so what the
  // groups share cancels). A group only one side has counts as empty on the other.
  Interval DifferenceBootstrap95(const GroupedSums& baseline, int resamples = 2000,
                                 std::uint64_t seed = 20261223) const;

 private:
  std::map<std::string, std::array<double, 2>> sums_;  // group -> {values, weights}
};

}  // namespace sgalign
