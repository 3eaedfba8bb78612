#include "sgalign/geometry/feature_matching.h"

#include <random>
#include <vector>

#include <gtest/gtest.h>

namespace sgalign {
namespace {

// Random non-negative descriptors (FPFH-like histograms) at random positions.
LocalFeatures RandomFeatures(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(0.F, 1.F);
  LocalFeatures f;
  f.descriptors.resize(static_cast<Eigen::Index>(n), kFpfhBins);
  for (std::size_t i = 0; i < n; ++i) {
    f.points.emplace_back(u(rng), u(rng), u(rng));
    f.normals.emplace_back(0.F, 0.F, 1.F);
    for (int b = 0; b < kFpfhBins; ++b) f.descriptors(static_cast<Eigen::Index>(i), b) = 100.F * u(rng);
  }
  return f;
}

void ExpectSame(const std::vector<PointCorrespondence>& a, const std::vector<PointCorrespondence>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].source, b[i].source) << i;
    EXPECT_EQ(a[i].reference, b[i].reference) << i;
    EXPECT_NEAR(a[i].score, b[i].score, 1e-4F) << i;
  }
}

// Both searches are exact, so every policy finds the same mutual nearest neighbours; kAuto
// switches to the kd-tree above kKdTreeMinKeypoints on both sides.
TEST(MatchFeatures, BruteForceKdTreeAndAutoFindTheSameMutualNeighbours) {
  for (const std::size_t n : {std::size_t{300}, kKdTreeMinKeypoints + 500}) {
    SCOPED_TRACE(n);
    const LocalFeatures src = RandomFeatures(n, 1);
    const LocalFeatures ref = RandomFeatures(n + 200, 2);
    FeatureMatchConfig brute;
    brute.search = FeatureSearch::kBruteForce;
    FeatureMatchConfig tree;
    tree.search = FeatureSearch::kKdTree;
    const FeatureMatchConfig automatic;
    const auto b = MatchFeatures(src, ref, brute);
    EXPECT_GT(b.size(), n / 20);
    ExpectSame(b, MatchFeatures(src, ref, tree));
    ExpectSame(b, MatchFeatures(src, ref, automatic));
  }
}

}  // namespace
}  // namespace sgalign
