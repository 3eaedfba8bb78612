#include "sgalign/geometry/object_icp.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "sgalign/geometry/metrics/registration_metrics.h"
#include "sgalign/geometry/rigid_transform.h"
#include "tests/support/synthetic_scenes.h"

namespace sgalign {
namespace {

// Three L-shaped objects (each sampled twice independently, 3 mm noise) laid out in a room, the
// reference copies moved by `gt`.
MatchedObjectSet ThreeObjects(const Eigen::Matrix4f& gt, std::uint64_t seed) {
  SyntheticRng rng(seed);
  std::vector<ObjectPointPair> pairs;
  const Eigen::Vector3f offsets[] = {{0.F, 0.F, 0.F}, {2.5F, 0.5F, 0.F}, {0.5F, 3.F, 0.2F}};
  for (const Eigen::Vector3f& at : offsets) {
    const Eigen::Matrix4f place = YawTranslationTransform(0.7F * at.x(), at);
    ObjectPointPair p;
    p.source = TransformPoints(place, SampleLShapedObject(800.F, 0.003F, rng));
    p.reference = TransformPoints(gt * place, SampleLShapedObject(800.F, 0.003F, rng));
    pairs.push_back(std::move(p));
  }
  return MatchedObjectSet(std::move(pairs));
}

Eigen::Matrix4f Tilted(float angle) {
  Eigen::Matrix4f t = Eigen::Matrix4f::Identity();
  t.topLeftCorner<3, 3>() = Eigen::AngleAxisf(angle, Eigen::Vector3f::UnitX()).toRotationMatrix();
  return t;
}

TEST(RefineObjectIcp, RecoversAKnownMotionAboutGravityFromANearbyStart) {
  const Eigen::Matrix4f gt = YawTranslationTransform(1.1F, {0.7F, -2.F, 0.1F});
  const MatchedObjectSet set = ThreeObjects(gt, 11);
  const Eigen::Matrix4f start = YawTranslationTransform(0.08F, {0.2F, 0.1F, 0.F}) * gt;
  const Eigen::Matrix4f t = RefineObjectIcp(set, start, ObjectIcpConfig{});
  EXPECT_LT(RelativeRotationErrorDeg(t, gt), 0.3);
  EXPECT_LT(RelativeTranslationErrorCm(t, gt), 1.0);
}

TEST(RefineObjectIcp, TakesOutASmallTiltOnlyWhenAllowed) {
  const Eigen::Matrix4f gt = Tilted(0.04F) * YawTranslationTransform(0.3F, {0.5F, 0.2F, 0.F});
  const MatchedObjectSet set = ThreeObjects(gt, 12);
  const Eigen::Matrix4f start = YawTranslationTransform(0.3F, {0.5F, 0.2F, 0.F});
  ObjectIcpConfig config;
  const Eigen::Matrix4f tilted = RefineObjectIcp(set, start, config);
  EXPECT_LT(RelativeRotationErrorDeg(tilted, gt), 0.3);
  EXPECT_NEAR(GravityTilt(tilted), 0.04F, 0.01F);
  config.max_tilt = 0.F;
  const Eigen::Matrix4f level = RefineObjectIcp(set, start, config);
  EXPECT_NEAR(GravityTilt(level), 0.F, 1e-5F);
  // A tilt beyond the bound is refused: the result about gravity stands.
  config.max_tilt = 0.01F;
  EXPECT_NEAR(GravityTilt(RefineObjectIcp(set, start, config)), 0.F, 1e-5F);
}

TEST(RefineObjectIcp, AnEmptySetLeavesTheStart) {
  const Eigen::Matrix4f start = YawTranslationTransform(0.2F, {1.F, 2.F, 3.F});
  EXPECT_TRUE(
      RefineObjectIcp(MatchedObjectSet(std::vector<ObjectPointPair>{}), start, ObjectIcpConfig{})
          .isApprox(start));
}

TEST(PoseScore, IsTheTruncatedQuadraticAgreementWeightedPerPair) {
  // One reference point; source points at 0, tau/2 and 2 tau from it: 1, 0.75 and 0.
  const float tau = 0.1F;
  ObjectPointPair a;
  a.reference = {{0.F, 0.F, 0.F}};
  a.source = {{0.F, 0.F, 0.F}, {0.05F, 0.F, 0.F}, {0.F, 0.2F, 0.F}};
  a.weight = 2.F;
  ObjectPointPair b;  // every point on its counterpart
  b.reference = {{5.F, 0.F, 0.F}};
  b.source = {{5.F, 0.F, 0.F}};
  b.weight = 0.5F;
  const MatchedObjectSet set({a, b});
  std::vector<float> per_pair;
  const float score = PoseScore(set, Eigen::Matrix4f::Identity(), tau, &per_pair);
  ASSERT_EQ(per_pair.size(), 2U);
  EXPECT_NEAR(per_pair[0], (1.F + 0.75F + 0.F) / 3.F, 1e-5F);
  EXPECT_NEAR(per_pair[1], 1.F, 1e-6F);
  EXPECT_NEAR(score, 2.F * per_pair[0] + 0.5F * per_pair[1], 1e-5F);
}

TEST(PoseScore, PairsEachObjectWithItsCounterpartOnlyNotWithTheNearestObject) {
  // Two objects swapped by a half turn lie on each other's place: all points lie on the other
  // object, none on its own counterpart, so the swapped pose scores 0.
  ObjectPointPair left;
  left.source = {{-1.F, 0.F, 0.F}};
  left.reference = {{-1.F, 0.F, 0.F}};
  ObjectPointPair right;
  right.source = {{1.F, 0.F, 0.F}};
  right.reference = {{1.F, 0.F, 0.F}};
  const MatchedObjectSet set({left, right});
  EXPECT_NEAR(PoseScore(set, Eigen::Matrix4f::Identity(), 0.1F), 2.F, 1e-6F);
  const Eigen::Matrix4f half_turn = YawTranslationTransform(static_cast<float>(M_PI), {0, 0, 0});
  EXPECT_NEAR(PoseScore(set, half_turn, 0.1F), 0.F, 1e-6F);
}

}  // namespace
}  // namespace sgalign
