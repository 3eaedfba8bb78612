#include "sgalign/preprocess/farthest_point_sampling.h"

#include <algorithm>
#include <random>
#include <set>

#include <gtest/gtest.h>

namespace sgalign {
namespace {

std::vector<Eigen::Vector3f> RandomCloud(int n, unsigned seed) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<float> u(-2.0F, 2.0F);
  std::vector<Eigen::Vector3f> pts(static_cast<std::size_t>(n));
  for (auto& p : pts) p = Eigen::Vector3f(u(gen), u(gen), u(gen));
  return pts;
}

// Plain greedy FPS from a given first index, same float arithmetic, first maximum on ties.
std::vector<std::int32_t> NaiveFps(const std::vector<Eigen::Vector3f>& pts, int count,
                                   std::int32_t first) {
  std::vector<float> dist(pts.size(), std::numeric_limits<float>::infinity());
  std::vector<bool> chosen(pts.size(), false);
  std::vector<std::int32_t> out{first};
  chosen[static_cast<std::size_t>(first)] = true;
  for (int k = 1; k < count; ++k) {
    const Eigen::Vector3f c = pts[static_cast<std::size_t>(out.back())];
    float best = -1.0F;
    std::int32_t best_i = -1;
    for (std::size_t i = 0; i < pts.size(); ++i) {
      const float dx = pts[i].x() - c.x();
      const float dy = pts[i].y() - c.y();
      const float dz = pts[i].z() - c.z();
      const float d = dx * dx + dy * dy + dz * dz;
      dist[i] = std::min(dist[i], d);
      if (!chosen[i] && dist[i] > best) {
        best = dist[i];
        best_i = static_cast<std::int32_t>(i);
      }
    }
    chosen[static_cast<std::size_t>(best_i)] = true;
    out.push_back(best_i);
  }
  return out;
}

TEST(FarthestPointSamplingTest, ReturnsRequestedNumberOfDistinctIndicesWhenEnoughPoints) {
  const auto pts = RandomCloud(5000, 1);
  auto idx = FarthestPointSample(pts, 512, 42);
  ASSERT_TRUE(idx.ok()) << idx.status().ToString();
  ASSERT_EQ(idx->size(), 512U);
  const std::set<std::int32_t> distinct(idx->begin(), idx->end());
  EXPECT_EQ(distinct.size(), 512U);
  EXPECT_GE(*distinct.begin(), 0);
  EXPECT_LT(*distinct.rbegin(), 5000);
}

TEST(FarthestPointSamplingTest, MatchesPlainGreedyImplementation) {
  // Sizes that are not multiples of the kernel's 16 lanes exercise the tail loop.
  for (const int n : {1, 7, 16, 33, 1001, 2050}) {
    const auto pts = RandomCloud(n, static_cast<unsigned>(n));
    const int count = std::min(n, 128);
    auto idx = FarthestPointSample(pts, count, 9);
    ASSERT_TRUE(idx.ok());
    EXPECT_EQ(*idx, NaiveFps(pts, count, (*idx)[0])) << "n = " << n;
  }
}

TEST(FarthestPointSamplingTest, PicksBothEndpointsOfALine) {
  std::vector<Eigen::Vector3f> line;
  for (int i = 0; i < 100; ++i) line.emplace_back(0.01F * static_cast<float>(i), 1.0F, 0.5F);
  int middle_starts = 0;
  for (std::uint64_t seed = 0; seed < 40; ++seed) {
    auto idx = FarthestPointSample(line, 3, seed);
    ASSERT_TRUE(idx.ok());
    const std::int32_t start = (*idx)[0];
    // The second sample is the endpoint farther from the start.
    EXPECT_EQ((*idx)[1], start < 50 ? 99 : 0) << "start " << start;
    // From a start in the middle third, the third sample is the other endpoint.
    if (start >= 34 && start <= 65) {
      ++middle_starts;
      EXPECT_EQ((*idx)[2], start < 50 ? 0 : 99) << "start " << start;
    }
  }
  EXPECT_GT(middle_starts, 0);
}

TEST(FarthestPointSamplingTest, SecondSampleIsFarthestFromTheFirst) {
  const auto pts = RandomCloud(777, 3);
  auto idx = FarthestPointSample(pts, 2, 5);
  ASSERT_TRUE(idx.ok());
  const Eigen::Vector3f first = pts[static_cast<std::size_t>((*idx)[0])];
  const float chosen = (pts[static_cast<std::size_t>((*idx)[1])] - first).squaredNorm();
  for (const auto& p : pts) EXPECT_LE((p - first).squaredNorm(), chosen);
}

TEST(FarthestPointSamplingTest, SameSeedGivesSameSamplesAndSeedMovesTheStart) {
  const auto pts = RandomCloud(3000, 4);
  auto a = FarthestPointSample(pts, 256, 123);
  auto b = FarthestPointSample(pts, 256, 123);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(*a, *b);
  std::set<std::int32_t> starts;
  for (std::uint64_t seed = 0; seed < 10; ++seed) starts.insert((*FarthestPointSample(pts, 1, seed))[0]);
  EXPECT_GT(starts.size(), 5U);
}

TEST(FarthestPointSamplingTest, SamplesWithReplacementCoveringEveryPointWhenTooFewPoints) {
  const auto pts = RandomCloud(100, 5);
  auto idx = FarthestPointSample(pts, 512, 7);
  ASSERT_TRUE(idx.ok());
  ASSERT_EQ(idx->size(), 512U);
  // The first 100 are a permutation of all points, in FPS order.
  std::vector<std::int32_t> head(idx->begin(), idx->begin() + 100);
  EXPECT_EQ(head, NaiveFps(pts, 100, head[0]));
  std::sort(head.begin(), head.end());
  for (std::int32_t i = 0; i < 100; ++i) EXPECT_EQ(head[static_cast<std::size_t>(i)], i);
  // The rest repeat valid points.
  for (std::size_t k = 100; k < idx->size(); ++k) {
    EXPECT_GE((*idx)[k], 0);
    EXPECT_LT((*idx)[k], 100);
  }
}

TEST(FarthestPointSamplingTest, ExactlyAsManyPointsAsSamplesIsAPermutation) {
  const auto pts = RandomCloud(512, 6);
  auto idx = FarthestPointSample(pts, 512, 1);
  ASSERT_TRUE(idx.ok());
  std::vector<std::int32_t> sorted = *idx;
  std::sort(sorted.begin(), sorted.end());
  for (std::int32_t i = 0; i < 512; ++i) EXPECT_EQ(sorted[static_cast<std::size_t>(i)], i);
}

TEST(FarthestPointSamplingTest, DuplicatePointsStillGiveDistinctIndices) {
  const std::vector<Eigen::Vector3f> same(300, Eigen::Vector3f(1.0F, 2.0F, 3.0F));
  auto idx = FarthestPointSample(same, 64, 2);
  ASSERT_TRUE(idx.ok());
  EXPECT_EQ(std::set<std::int32_t>(idx->begin(), idx->end()).size(), 64U);
}

TEST(FarthestPointSamplingTest, SinglePointIsRepeated) {
  const std::vector<Eigen::Vector3f> one{Eigen::Vector3f(1.0F, 1.0F, 1.0F)};
  auto idx = FarthestPointSample(one, 4, 0);
  ASSERT_TRUE(idx.ok());
  EXPECT_EQ(*idx, (std::vector<std::int32_t>{0, 0, 0, 0}));
}

TEST(FarthestPointSamplingTest, RejectsEmptyInputAndNonPositiveCount) {
  EXPECT_EQ(FarthestPointSample({}, 10, 0).status().code(), StatusCode::kInvalidArgument);
  const auto pts = RandomCloud(10, 7);
  EXPECT_EQ(FarthestPointSample(pts, 0, 0).status().code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace sgalign
