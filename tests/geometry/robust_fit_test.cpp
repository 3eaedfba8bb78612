#include "sgalign/geometry/robust_fit.h"

#include <vector>

#include <gtest/gtest.h>

#include "sgalign/geometry/metrics/registration_metrics.h"
#include "sgalign/geometry/rigid_transform.h"
#include "tests/support/synthetic_scenes.h"

namespace sgalign {
namespace {

// `inliers` correspondences exact up to 1 cm noise under `gt`, then `outliers` random pairs in
// the same 4 m box, shuffled together.
std::vector<PointCorrespondence> Synthetic(const Eigen::Matrix4f& gt, int inliers, int outliers,
                                           std::uint64_t seed) {
  SyntheticRng rng(seed);
  std::vector<PointCorrespondence> c;
  for (int i = 0; i < inliers + outliers; ++i) {
    const Eigen::Vector3f p(rng.Uniform(-2, 2), rng.Uniform(-2, 2), rng.Uniform(0, 2.5F));
    Eigen::Vector3f q = TransformPoint(gt, p) +
                        Eigen::Vector3f(rng.Normal(0.006F), rng.Normal(0.006F), rng.Normal(0.006F));
    if (i >= inliers) q = TransformPoint(gt, Eigen::Vector3f(rng.Uniform(-2, 2), rng.Uniform(-2, 2), rng.Uniform(0, 2.5F)));
    c.push_back({p, q, 1.F});
  }
  for (std::size_t i = c.size() - 1; i > 0; --i)
    std::swap(c[i], c[static_cast<std::size_t>(rng.Below(static_cast<int>(i) + 1))]);
  return c;
}

class RobustFitTest : public ::testing::TestWithParam<RobustEstimator> {};

TEST_P(RobustFitTest, RecoversAKnownTransformWithHalfTheCorrespondencesWrong) {
  SyntheticRng rng(11);
  const Eigen::Matrix4f gt = RandomRigidTransform(rng, 3.F);
  const auto c = Synthetic(gt, 200, 200, 12);
  const RigidFit fit = FitRigidRobust(c, RansacConfig{}, GetParam());
  ASSERT_TRUE(fit.success) << fit.failure_reason;
  EXPECT_LT(RelativeRotationErrorDeg(fit.transform, gt), 0.5);
  EXPECT_LT(RelativeTranslationErrorCm(fit.transform, gt), 1.0);
  // Inliers: nearly all of the 200 true pairs (1 cm noise against a 3 cm threshold), few others.
  EXPECT_GE(fit.inliers.size(), 190U);
  EXPECT_LE(fit.inliers.size(), 215U);
}

TEST_P(RobustFitTest, RecoversAKnownTransformWithNinetyPercentOutliers) {
  SyntheticRng rng(21);
  const Eigen::Matrix4f gt = RandomRigidTransform(rng, 3.F);
  const auto c = Synthetic(gt, 60, 540, 22);
  const RigidFit fit = FitRigidRobust(c, RansacConfig{}, GetParam());
  ASSERT_TRUE(fit.success) << fit.failure_reason;
  EXPECT_LT(RelativeRotationErrorDeg(fit.transform, gt), 1.0);
  EXPECT_LT(RelativeTranslationErrorCm(fit.transform, gt), 2.0);
}

TEST_P(RobustFitTest, TwoCorrespondencesAreNotEnough) {
  const auto c = Synthetic(Eigen::Matrix4f::Identity(), 2, 0, 1);
  const RigidFit fit = FitRigidRobust(c, RansacConfig{}, GetParam());
  EXPECT_FALSE(fit.success);
  EXPECT_NE(fit.failure_reason.find("fewer than 3"), std::string::npos);
  EXPECT_TRUE(fit.transform.isIdentity());
}

INSTANTIATE_TEST_SUITE_P(BothEstimators, RobustFitTest,
                         ::testing::Values(RobustEstimator::kRansac, RobustEstimator::kPclRansac),
                         [](const auto& param_info) {
                           return param_info.param == RobustEstimator::kRansac ? std::string("Own")
                                                                         : std::string("Pcl");
                         });

TEST(FitRigidRansac, IsDeterministicForAGivenSeed) {
  SyntheticRng rng(31);
  const Eigen::Matrix4f gt = RandomRigidTransform(rng, 2.F);
  const auto c = Synthetic(gt, 100, 300, 32);
  const RigidFit a = FitRigidRansac(c, RansacConfig{});
  const RigidFit b = FitRigidRansac(c, RansacConfig{});
  EXPECT_EQ(a.inliers, b.inliers);
  EXPECT_EQ(a.iterations, b.iterations);
  EXPECT_TRUE(a.transform.isApprox(b.transform, 0.F));
}

TEST(FitRigidRansac, StopsEarlyWhenTheInlierRatioIsHigh) {
  // With 90% inliers, 0.999 confidence needs log(0.001) / log(1 - 0.9^3) = 6 samples.
  const auto c = Synthetic(YawTranslationTransform(0.5F, {1, 0, 0}), 360, 40, 41);
  const RigidFit fit = FitRigidRansac(c, RansacConfig{});
  ASSERT_TRUE(fit.success);
  EXPECT_LT(fit.iterations, 100);
}

TEST(FitRigidRansac, CollinearCorrespondencesGiveNoModel) {
  std::vector<PointCorrespondence> c;
  for (int i = 0; i < 20; ++i) {
    const Eigen::Vector3f p(0.1F * static_cast<float>(i), 0, 0);
    c.push_back({p, p, 1.F});
  }
  const RigidFit fit = FitRigidRansac(c, RansacConfig{});
  EXPECT_FALSE(fit.success);
  EXPECT_NE(fit.failure_reason.find("non-degenerate"), std::string::npos);
}

}  // namespace
}  // namespace sgalign
