#include "sgalign/preprocess/hull_corners.h"

#include <algorithm>
#include <iterator>
#include <random>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

namespace sgalign::detail {
namespace {

std::vector<Eigen::Vector3d> Centred(std::vector<Eigen::Vector3d> pts) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : pts) mean += p;
  mean /= static_cast<double>(pts.size());
  for (auto& p : pts) p -= mean;
  return pts;
}

// Points on a box's surface with Gaussian noise, like a scanned object, in float precision.
std::vector<Eigen::Vector3d> NoisyBox(int n, double noise, unsigned seed) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> g(0.0, noise);
  const Eigen::Vector3d size(0.3 + u(gen), 0.3 + u(gen), 0.3 + u(gen));
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < n; ++i) {
    Eigen::Vector3d t(u(gen), u(gen), u(gen));
    t[i % 3] = (i / 3) % 2 == 0 ? 0.0 : 1.0;
    const Eigen::Vector3d p = t.cwiseProduct(size) + Eigen::Vector3d(g(gen), g(gen), g(gen));
    pts.push_back(p.cast<float>().cast<double>());
  }
  return Centred(pts);
}

std::vector<Eigen::Vector3d> Ball(int n, unsigned seed) {
  std::mt19937 gen(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < n; ++i) pts.emplace_back(g(gen), g(gen), g(gen));
  return Centred(pts);
}

TEST(HullCornersTest, QuickhullFindsExactlyQhullsVerticesOnObjectClouds) {
  // With a tolerance far below the noise there is no judgement call: both must agree exactly.
  for (unsigned seed = 0; seed < 40; ++seed) {
    const int n = 60 + static_cast<int>(seed) * 97;
    const auto pts = NoisyBox(n, seed % 3 == 0 ? 0.0 : 0.002, seed);
    auto quick = QuickhullCorners(pts, 1e-9);
    auto qhull = QhullCorners(pts, 1e-9);
    ASSERT_TRUE(quick.has_value()) << "seed " << seed;
    ASSERT_TRUE(qhull.has_value()) << "seed " << seed;
    EXPECT_EQ(*quick, *qhull) << "seed " << seed << ", " << n << " points";
  }
}

Eigen::Vector3d MeanOf(const std::vector<Eigen::Vector3d>& pts, const std::vector<std::int32_t>& idx) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const std::int32_t i : idx) sum += pts[static_cast<std::size_t>(i)];
  return sum / static_cast<double>(idx.size());
}

TEST(HullCornersTest, AtTheWorkingToleranceQuickhullAndQhullDifferOnlyInBorderlineCorners) {
  // At 1e-5 both merge near-coplanar faces, each by its own rule; only corners within a few
  // tolerances of the others' hull may differ, and the barycentre barely moves.
  for (unsigned seed = 0; seed < 40; ++seed) {
    const auto pts = NoisyBox(300 + static_cast<int>(seed) * 61, 0.002, seed);
    auto quick = QuickhullCorners(pts, 1e-5);
    auto qhull = QhullCorners(pts, 1e-5);
    ASSERT_TRUE(quick.has_value() && qhull.has_value()) << "seed " << seed;
    std::vector<std::int32_t> differing;
    std::set_symmetric_difference(quick->begin(), quick->end(), qhull->begin(), qhull->end(),
                                  std::back_inserter(differing));
    EXPECT_LE(differing.size(), std::max<std::size_t>(3, qhull->size() / 20)) << "seed " << seed;
    EXPECT_LT((MeanOf(pts, *quick) - MeanOf(pts, *qhull)).norm(), 0.03) << "seed " << seed;
  }
}

TEST(HullCornersTest, QuickhullAgreesWithQhullOnGaussianBalls) {
  for (unsigned seed = 0; seed < 20; ++seed) {
    const auto pts = Ball(50 + static_cast<int>(seed) * 200, seed);
    auto quick = QuickhullCorners(pts, 1e-9);
    auto qhull = QhullCorners(pts, 1e-9);
    ASSERT_TRUE(quick.has_value() && qhull.has_value()) << "seed " << seed;
    EXPECT_EQ(*quick, *qhull) << "seed " << seed;
  }
}

TEST(HullCornersTest, GridPointsOnACubeHaveOnlyTheEightCorners) {
  // Every point lies on a face, an edge or a corner of the cube, exactly.
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i <= 6; ++i) {
    for (int j = 0; j <= 6; ++j) {
      for (int k = 0; k <= 6; ++k) {
        if (i == 0 || i == 6 || j == 0 || j == 6 || k == 0 || k == 6) {
          pts.emplace_back(i / 6.0 - 0.5, j / 6.0 - 0.5, k / 6.0 - 0.5);
        }
      }
    }
  }
  auto quick = QuickhullCorners(pts, 1e-5);
  ASSERT_TRUE(quick.has_value());
  EXPECT_EQ(quick->size(), 8U);
  for (const std::int32_t c : *quick) {
    EXPECT_DOUBLE_EQ(std::abs(pts[static_cast<std::size_t>(c)].x()), 0.5);
    EXPECT_DOUBLE_EQ(std::abs(pts[static_cast<std::size_t>(c)].y()), 0.5);
    EXPECT_DOUBLE_EQ(std::abs(pts[static_cast<std::size_t>(c)].z()), 0.5);
  }
  EXPECT_EQ(quick, QhullCorners(pts, 1e-5));
}

TEST(HullCornersTest, FlatInputIsLeftToTheFallback) {
  std::vector<Eigen::Vector3d> square;
  for (int i = 0; i < 30; ++i) square.emplace_back(i % 5 * 0.1, i / 5 * 0.1, 0.0);
  EXPECT_FALSE(QuickhullCorners(Centred(square), 1e-5).has_value());
  EXPECT_FALSE(QhullCorners(Centred(square), 1e-5).has_value());
  EXPECT_FALSE(QuickhullCorners(std::vector<Eigen::Vector3d>(3), 1e-5).has_value());
}

}  // namespace
}  // namespace sgalign::detail
