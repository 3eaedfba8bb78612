#include "sgalign/geometry/metrics/registration_metrics.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "sgalign/geometry/rigid_transform.h"

namespace sgalign {
namespace {

constexpr float kPi = 3.14159265358979F;

TEST(RelativeRotationError, IsTheAngleBetweenTheRotationsInDegrees) {
  const Eigen::Matrix4f gt = YawTranslationTransform(0.3F, {1, 2, 3});
  const Eigen::Matrix4f est = YawTranslationTransform(0.3F + 10.F * kPi / 180.F, {1, 2, 3});
  EXPECT_NEAR(RelativeRotationErrorDeg(est, gt), 10.0, 1e-3);
  EXPECT_NEAR(RelativeRotationErrorDeg(gt, gt), 0.0, 1e-2);
}

TEST(RelativeRotationError, HalfTurnIs180Degrees) {
  const Eigen::Matrix4f est = YawTranslationTransform(kPi, {0, 0, 0});
  EXPECT_NEAR(RelativeRotationErrorDeg(est, Eigen::Matrix4f::Identity()), 180.0, 1e-2);
}

TEST(RelativeTranslationError, IsTheTranslationDistanceInCentimetres) {
  const Eigen::Matrix4f gt = YawTranslationTransform(0.F, {1, 2, 3});
  const Eigen::Matrix4f est = YawTranslationTransform(0.5F, {1.03F, 2.04F, 3});
  EXPECT_NEAR(RelativeTranslationErrorCm(est, gt), 5.0, 1e-3);
}

TEST(GroundTruthRmse, MeasuresHowFarTheEstimateMovesEachPointFromItsTrueImage) {
  const std::vector<Eigen::Vector3f> pts = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 1}};
  const Eigen::Matrix4f gt = YawTranslationTransform(0.7F, {2, -1, 0.5F});
  // The estimate is the truth followed by a 0.1 m shift: every point is off by exactly 0.1 m.
  const Eigen::Matrix4f est = YawTranslationTransform(0.F, {0.1F, 0, 0}) * gt;
  EXPECT_NEAR(GroundTruthRmse(pts, est, gt), 0.1, 1e-5);
  EXPECT_NEAR(GroundTruthRmse(pts, gt, gt), 0.0, 1e-6);
}

TEST(GroundTruthRmse, RotationErrorGrowsWithDistanceFromTheAxis) {
  // A yaw error of theta moves a point at radius r by 2 r sin(theta / 2).
  const std::vector<Eigen::Vector3f> pts = {{2, 0, 0}, {0, 2, 0}, {-2, 0, 0}, {0, -2, 0}};
  const float theta = 0.1F;
  const double expected = 2.0 * 2.0 * std::sin(theta / 2.0);
  EXPECT_NEAR(GroundTruthRmse(pts, YawTranslationTransform(theta, {0, 0, 0}), Eigen::Matrix4f::Identity()),
              expected, 1e-5);
}

TEST(InlierRatio, CountsCorrespondencesWithinTenCentimetresUnderTheTruth) {
  const Eigen::Matrix4f gt = YawTranslationTransform(1.F, {0.5F, 0, 0});
  std::vector<PointCorrespondence> c;
  for (int i = 0; i < 10; ++i) {
    const Eigen::Vector3f p(static_cast<float>(i), 0, 0);
    // 3 exact, 3 off by 5 cm (inliers), 4 off by 20 cm (outliers).
    const float off = i < 3 ? 0.F : (i < 6 ? 0.05F : 0.2F);
    c.push_back({p, TransformPoint(gt, p) + Eigen::Vector3f(0, 0, off), 1.F});
  }
  EXPECT_DOUBLE_EQ(InlierRatio(c, gt), 0.6);
  EXPECT_DOUBLE_EQ(InlierRatio({}, gt), 0.0);
}

TEST(ModifiedChamferDistance, IsZeroForAPerfectEstimateOfIdenticalClouds) {
  const std::vector<Eigen::Vector3f> src = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  const Eigen::Matrix4f gt = YawTranslationTransform(0.4F, {1, 1, 0});
  const auto ref = TransformPoints(gt, src);
  EXPECT_NEAR(ModifiedChamferDistance(src, ref, src, ref, gt), 0.0, 1e-10);
}

TEST(ModifiedChamferDistance, SumsBothMeanSquaredNearestDistances) {
  // Source points on a line, reference the same line shifted by 0.1 m in z; identity estimate.
  const std::vector<Eigen::Vector3f> src = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  const std::vector<Eigen::Vector3f> ref = {{0, 0, 0.1F}, {1, 0, 0.1F}, {2, 0, 0.1F}};
  // Each direction: every nearest distance is 0.1 m, squared 0.01; total 0.02.
  EXPECT_NEAR(ModifiedChamferDistance(src, ref, src, ref, Eigen::Matrix4f::Identity()), 0.02, 1e-7);
}

TEST(ModifiedChamferDistance, ComparesAgainstTheRawCloudsNotThePartialOnes) {
  // P is one point; the raw reference has a point exactly where P lands, the partial Q does not.
  const std::vector<Eigen::Vector3f> p = {{0, 0, 0}};
  const std::vector<Eigen::Vector3f> q = {{0, 0, 1}};
  const std::vector<Eigen::Vector3f> q_raw = {{0, 0, 0}, {0, 0, 1}};
  const std::vector<Eigen::Vector3f> p_raw = {{0, 0, 0}, {0, 0, 1}};
  EXPECT_NEAR(ModifiedChamferDistance(p, q, p_raw, q_raw, Eigen::Matrix4f::Identity()), 0.0, 1e-10);
  EXPECT_NEAR(ModifiedChamferDistance(p, q, p, q, Eigen::Matrix4f::Identity()), 2.0, 1e-6);
}

TEST(RegistrationSummary, RecallAndMeansFollowThePaperProtocol) {
  RegistrationMetricsAccumulator acc;
  PairRegistrationMetrics good;
  good.estimated = true;
  good.rre_deg = 1.0;
  good.rte_cm = 2.0;
  good.rmse = 0.05;
  good.registered = true;
  good.inlier_ratio = 0.5;
  good.feature_match = true;
  good.chamfer = 0.01;
  PairRegistrationMetrics bad = good;
  bad.rre_deg = 30.0;
  bad.rte_cm = 100.0;
  bad.rmse = 1.0;
  bad.registered = false;
  bad.inlier_ratio = 0.02;
  bad.feature_match = false;
  bad.chamfer = 0.5;
  PairRegistrationMetrics failed;  // no estimate
  acc.Add(good);
  acc.Add(bad);
  acc.Add(failed);
  const RegistrationSummary s = acc.Finish();
  EXPECT_EQ(s.pairs, 3);
  EXPECT_EQ(s.estimated, 2);
  EXPECT_NEAR(s.registration_recall, 1.0 / 3.0, 1e-12);
  EXPECT_NEAR(s.feature_match_recall, 1.0 / 3.0, 1e-12);
  EXPECT_NEAR(s.mean_rre_deg, 15.5, 1e-12);
  EXPECT_NEAR(s.mean_rte_cm, 51.0, 1e-12);
  EXPECT_NEAR(s.mean_chamfer, 0.255, 1e-12);
  EXPECT_NEAR(s.mean_rre_deg_recalled, 1.0, 1e-12);
  EXPECT_NEAR(s.mean_rte_cm_recalled, 2.0, 1e-12);
}

TEST(EvaluatePairRegistration, AFailedRegistrationIsNotRegisteredButKeepsItsInlierRatio) {
  const Eigen::Matrix4f gt = YawTranslationTransform(0.5F, {1, 0, 0});
  const std::vector<Eigen::Vector3f> pts = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  std::vector<PointCorrespondence> corr;
  for (const auto& p : pts) corr.push_back({p, TransformPoint(gt, p), 1.F});
  PairRegistrationInput in;
  in.success = false;
  in.gt = gt;
  in.gt_source_points = pts;
  in.correspondences = corr;
  const auto m = EvaluatePairRegistration(in);
  EXPECT_FALSE(m.estimated);
  EXPECT_FALSE(m.registered);
  EXPECT_DOUBLE_EQ(m.inlier_ratio, 1.0);
  EXPECT_TRUE(m.feature_match);

  in.success = true;
  in.est = gt;
  const auto ref = TransformPoints(gt, pts);
  in.source = pts;
  in.reference = ref;
  const auto ok = EvaluatePairRegistration(in);
  EXPECT_TRUE(ok.registered);
  EXPECT_NEAR(ok.rre_deg, 0.0, 0.05);
  EXPECT_NEAR(ok.rte_cm, 0.0, 1e-4);
  EXPECT_NEAR(ok.chamfer, 0.0, 1e-10);
}

// RR counts RMSE < 0.2 m and FMR counts IR > 0.05, both strictly (paper supp.).
TEST(EvaluatePairRegistration, RegistrationRecallAndFeatureMatchRecallUseStrictThresholds) {
  const std::vector<Eigen::Vector3f> pts = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  PairRegistrationInput in;
  in.success = true;
  in.gt_source_points = pts;
  in.source = pts;
  in.reference = pts;
  // A pure translation error of d moves every point by d: RMSE = d.
  in.est = YawTranslationTransform(0.F, {0.19F, 0, 0});
  EXPECT_TRUE(EvaluatePairRegistration(in).registered);
  in.est = YawTranslationTransform(0.F, {0.21F, 0, 0});
  const auto far = EvaluatePairRegistration(in);
  EXPECT_TRUE(far.estimated);
  EXPECT_FALSE(far.registered);
  EXPECT_NEAR(far.rmse, 0.21, 1e-6);
  EXPECT_NEAR(far.rte_cm, 21.0, 1e-4);

  // 20 correspondences, exact under the truth (identity) or 1 m off.
  const auto with_inliers = [](int inliers) {
    std::vector<PointCorrespondence> c;
    for (int i = 0; i < 20; ++i) {
      const Eigen::Vector3f p(static_cast<float>(i), 0, 0);
      c.push_back({p, p + Eigen::Vector3f(0, 0, i < inliers ? 0.F : 1.F), 1.F});
    }
    return c;
  };
  const auto one = with_inliers(1);  // IR = 0.05 exactly: not a feature match
  in.correspondences = one;
  EXPECT_DOUBLE_EQ(EvaluatePairRegistration(in).inlier_ratio, 0.05);
  EXPECT_FALSE(EvaluatePairRegistration(in).feature_match);
  const auto two = with_inliers(2);  // IR = 0.10
  in.correspondences = two;
  EXPECT_TRUE(EvaluatePairRegistration(in).feature_match);
}

TEST(ModifiedChamferDistance, ARotationErrorOfAPointOnTheAxisAndOneOffItAddsUp) {
  // P = {(0,0,0), (1,0,0)}; estimate: a quarter turn about z. (0,0,0) stays, (1,0,0) goes to
  // (0,1,0). Q = P = the raw clouds. Forward: nearest of (0,0,0) is 0; of (0,1,0) is (0,0,0) at
  // 1 m -> mean 0.5. Backward: (0,0,0) -> 0; (1,0,0) -> nearest of {(0,0,0), (0,1,0)} at 1 m
  // -> mean 0.5. CD = 1.
  const std::vector<Eigen::Vector3f> p = {{0, 0, 0}, {1, 0, 0}};
  const Eigen::Matrix4f est = YawTranslationTransform(kPi / 2.F, {0, 0, 0});
  EXPECT_NEAR(ModifiedChamferDistance(p, p, p, p, est), 1.0, 1e-6);
}

}  // namespace
}  // namespace sgalign
