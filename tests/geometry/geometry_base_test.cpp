// kd-tree, rigid fits and the voxel grid.
#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <vector>

#include <gtest/gtest.h>

#include "sgalign/core/point_kdtree.h"
#include "sgalign/geometry/metrics/registration_metrics.h"
#include "sgalign/geometry/rigid_transform.h"
#include "sgalign/geometry/voxel_downsample.h"
#include "tests/support/synthetic_scenes.h"

namespace sgalign {
namespace {

TEST(PointKdTree, FindsTheSameNeighboursAsBruteForce) {
  SyntheticRng rng(3);
  std::vector<Eigen::Vector3f> pts;
  for (int i = 0; i < 500; ++i) pts.emplace_back(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1));
  const PointKdTree tree(pts);
  std::vector<Neighbour> nn;
  for (int q = 0; q < 50; ++q) {
    const Eigen::Vector3f x(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1));
    std::vector<float> d2;
    for (const auto& p : pts) d2.push_back((p - x).squaredNorm());
    std::vector<float> sorted = d2;
    std::sort(sorted.begin(), sorted.end());
    EXPECT_FLOAT_EQ(tree.Nearest(x)->squared_distance, sorted[0]);
    tree.KNearest(x, 5, nn);
    ASSERT_EQ(nn.size(), 5U);
    for (int k = 0; k < 5; ++k) EXPECT_FLOAT_EQ(nn[static_cast<std::size_t>(k)].squared_distance, sorted[static_cast<std::size_t>(k)]);
    tree.WithinRadius(x, 0.3F, nn);
    EXPECT_EQ(nn.size(), static_cast<std::size_t>(std::count_if(d2.begin(), d2.end(), [](float v) { return v < 0.09F; })));
  }
}

TEST(PointKdTree, NearestAndNearestWithinAgreeWithTheTreeToTheBit) {
  // Small trees scan (kScanMaxPoints, on AVX-512 CPUs), larger ones descend; KNearest(1) always
  // descends. Same point, same squared distance; NearestWithin is Nearest cut at its bound,
  // the bound included.
  SyntheticRng rng(5);
  for (std::size_t n : {1U, 2U, 15U, 16U, 17U, 64U, 256U, 512U, 513U, 2000U}) {
    std::vector<Eigen::Vector3f> pts;
    for (std::size_t i = 0; i < n; ++i)
      pts.emplace_back(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1));
    const PointKdTree tree(pts);
    std::vector<Neighbour> nn;
    for (int q = 0; q < 300; ++q) {
      const Eigen::Vector3f x(rng.Uniform(-2, 2), rng.Uniform(-2, 2), rng.Uniform(-2, 2));
      tree.KNearest(x, 1, nn);
      ASSERT_EQ(nn.size(), 1U);
      const auto near = tree.Nearest(x);
      ASSERT_TRUE(near.has_value());
      EXPECT_EQ(near->index, nn[0].index) << n;
      EXPECT_EQ(near->squared_distance, nn[0].squared_distance) << n;
      for (float bound : {0.01F, 0.1F, nn[0].squared_distance, 10.F}) {
        const auto within = tree.NearestWithin(x, bound);
        if (nn[0].squared_distance <= bound) {
          ASSERT_TRUE(within.has_value()) << n << " bound " << bound;
          EXPECT_EQ(within->index, nn[0].index) << n;
          EXPECT_EQ(within->squared_distance, nn[0].squared_distance) << n;
        } else {
          EXPECT_FALSE(within.has_value()) << n << " bound " << bound;
        }
      }
    }
  }
  EXPECT_FALSE(PointKdTree({}).Nearest({0, 0, 0}).has_value());
  EXPECT_FALSE(PointKdTree({{0, 0, 0}}).NearestWithin({1, 0, 0}, -1.F).has_value());
}

TEST(PointKdTree, StaysValidAfterAMove) {
  PointKdTree a(std::vector<Eigen::Vector3f>{{0, 0, 0}, {1, 0, 0}});
  PointKdTree b(std::move(a));
  EXPECT_EQ(b.Nearest({0.9F, 0, 0})->index, 1U);
  EXPECT_FALSE(PointKdTree(std::vector<Eigen::Vector3f>{}).Nearest({0, 0, 0}).has_value());
}

TEST(FitRigidTransform, RecoversAKnownTransformFromExactPairs) {
  SyntheticRng rng(5);
  const Eigen::Matrix4f t = RandomRigidTransform(rng, 3.F);
  std::vector<Eigen::Vector3f> src;
  for (int i = 0; i < 20; ++i) src.emplace_back(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1));
  const auto fit = FitRigidTransform(src, TransformPoints(t, src));
  ASSERT_TRUE(fit.has_value());
  EXPECT_LT(RelativeRotationErrorDeg(*fit, t), 1e-2);
  EXPECT_LT(RelativeTranslationErrorCm(*fit, t), 1e-3);
}

TEST(FitRigidTransform, RefusesCollinearPoints) {
  const std::vector<Eigen::Vector3f> line = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {3, 0, 0}};
  EXPECT_FALSE(FitRigidTransform(line, line).has_value());
  EXPECT_FALSE(FitRigidTransform(std::vector<Eigen::Vector3f>{{0, 0, 0}, {1, 0, 0}},
                                 std::vector<Eigen::Vector3f>{{0, 0, 0}, {1, 0, 0}})
                   .has_value());
}

TEST(FitYawTranslation, RecoversYawAndTranslationAndIgnoresTilt) {
  const Eigen::Matrix4f t = YawTranslationTransform(2.5F, {1.F, -2.F, 0.3F});
  const std::vector<Eigen::Vector3f> src = {{0, 0, 0}, {2, 0, 1}, {0, 3, 0.5F}, {1, 1, 2}};
  const auto fit = FitYawTranslation(src, TransformPoints(t, src));
  ASSERT_TRUE(fit.has_value());
  EXPECT_LT(RelativeRotationErrorDeg(*fit, t), 1e-2);
  EXPECT_LT(RelativeTranslationErrorCm(*fit, t), 1e-3);
  EXPECT_NEAR((*fit)(2, 2), 1.F, 1e-6);  // rotation about z only
}

// A minimal sample (two points) at yaws in every quadrant: the rotation's cosine and sine come
// from the sums directly, with the sign of each.
TEST(FitYawTranslation, TwoPointsGiveTheYawInEveryQuadrant) {
  const std::vector<Eigen::Vector3f> src = {{0.5F, -0.2F, 0.F}, {-1.F, 2.F, 0.4F}};
  for (const float yaw : {-3.1F, -1.7F, -0.2F, 0.F, 0.7F, 1.8F, 3.1F}) {
    const Eigen::Matrix4f t = YawTranslationTransform(yaw, {-0.4F, 1.5F, 0.1F});
    const auto fit = FitYawTranslation(src, TransformPoints(t, src));
    ASSERT_TRUE(fit.has_value()) << yaw;
    EXPECT_TRUE(fit->isApprox(t, 1e-5F)) << "yaw " << yaw << "\n" << *fit << "\n" << t;
  }
}

TEST(InverseRigidTransform, ComposesToIdentity) {
  SyntheticRng rng(9);
  const Eigen::Matrix4f t = RandomRigidTransform(rng, 5.F);
  EXPECT_TRUE((InverseRigidTransform(t) * t).isApprox(Eigen::Matrix4f::Identity(), 1e-5F));
}

TEST(VoxelDownsample, KeepsOneCentroidPerOccupiedVoxel) {
  const std::vector<Eigen::Vector3f> pts = {{0.01F, 0.01F, 0.01F}, {0.03F, 0.03F, 0.03F},  // voxel (0,0,0)
                                            {0.15F, 0.01F, 0.01F},                          // voxel (1,0,0)
                                            {-0.05F, 0.02F, 0.02F}};                        // voxel (-1,0,0)
  const auto out = VoxelDownsample(pts, 0.1F);
  ASSERT_EQ(out.size(), 3U);
  EXPECT_TRUE(out[0].isApprox(Eigen::Vector3f(-0.05F, 0.02F, 0.02F)));
  EXPECT_TRUE(out[1].isApprox(Eigen::Vector3f(0.02F, 0.02F, 0.02F)));
  EXPECT_TRUE(out[2].isApprox(Eigen::Vector3f(0.15F, 0.01F, 0.01F)));
}

TEST(VoxelDownsample, DoesNotDependOnInputOrderAndDropsNonFinitePoints) {
  SyntheticRng rng(1);
  std::vector<Eigen::Vector3f> pts;
  for (int i = 0; i < 300; ++i) pts.emplace_back(rng.Uniform(0, 1), rng.Uniform(0, 1), rng.Uniform(0, 1));
  std::vector<Eigen::Vector3f> reversed(pts.rbegin(), pts.rend());
  reversed.emplace_back(std::numeric_limits<float>::quiet_NaN(), 0.F, 0.F);
  EXPECT_EQ(VoxelDownsample(pts, 0.2F), VoxelDownsample(reversed, 0.2F));
  EXPECT_EQ(VoxelDownsample(reversed, 0.F).size(), pts.size());
}

// The centroids in the order of their cells (lexicographic, x first), each summed in the input
// order: both of VoxelDownsample's sorts (the packed key of a cloud within 2^21 cells per axis,
// and the three-part key of a wider one) give exactly this.
TEST(VoxelDownsample, BothKeyFormsGiveTheCellsInOrderToTheBit) {
  const auto reference = [](const std::vector<Eigen::Vector3f>& pts, float voxel) {
    std::map<std::array<std::int64_t, 3>, std::vector<std::size_t>> cells;
    const double inv = 1.0 / static_cast<double>(voxel);
    for (std::size_t i = 0; i < pts.size(); ++i) {
      cells[{static_cast<std::int64_t>(std::floor(pts[i].x() * inv)),
             static_cast<std::int64_t>(std::floor(pts[i].y() * inv)),
             static_cast<std::int64_t>(std::floor(pts[i].z() * inv))}]
          .push_back(i);
    }
    std::vector<Eigen::Vector3f> out;
    for (const auto& [key, members] : cells) {
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      for (std::size_t i : members) sum += pts[i].cast<double>();
      out.push_back((sum / static_cast<double>(members.size())).cast<float>());
    }
    return out;
  };
  SyntheticRng rng(4);
  std::vector<Eigen::Vector3f> room;
  for (int i = 0; i < 5000; ++i) {
    room.emplace_back(rng.Uniform(-3, 5), rng.Uniform(-2, 4), rng.Uniform(-0.1F, 2.5F));
  }
  EXPECT_EQ(VoxelDownsample(room, 0.05F), reference(room, 0.05F));
  std::vector<Eigen::Vector3f> wide = room;  // 200 km apart: more than 2^21 cells of 5 cm
  wide.emplace_back(2e5F, 1.F, 1.F);
  wide.emplace_back(-1.F, -3e5F, 0.5F);
  EXPECT_EQ(VoxelDownsample(wide, 0.05F), reference(wide, 0.05F));
}

TEST(SpreadSubsample, KeepsShortListsAndSpreadsDistinctPicksOverLongOnes) {
  std::vector<Eigen::Vector3f> line;
  for (int i = 0; i < 1000; ++i) line.emplace_back(static_cast<float>(i), 0.F, 0.F);
  EXPECT_EQ(SpreadSubsample(line, 1000), line);
  EXPECT_EQ(SpreadSubsample(line, 5000), line);
  // n = 1000: the golden step 382 shares a factor with n, the next coprime one is used.
  for (std::size_t keep : {1U, 7U, 100U, 999U}) {
    const auto picked = SpreadSubsample(line, keep);
    ASSERT_EQ(picked.size(), keep);
    for (std::size_t i = 1; i < picked.size(); ++i) {
      EXPECT_LT(picked[i - 1].x(), picked[i].x()) << "in order, no repeat";
    }
  }
  // Even: no gap between neighbouring picks (or to the ends) over 3x the mean gap of 10.
  const auto hundred = SpreadSubsample(line, 100);
  float widest = std::max(hundred.front().x(), 999.F - hundred.back().x());
  for (std::size_t i = 1; i < hundred.size(); ++i) {
    widest = std::max(widest, hundred[i].x() - hundred[i - 1].x());
  }
  EXPECT_LE(widest, 30.F);
  EXPECT_EQ(SpreadSubsample(line, 100), hundred);  // deterministic
  EXPECT_TRUE(SpreadSubsample(line, 0).empty());
}

}  // namespace
}  // namespace sgalign
