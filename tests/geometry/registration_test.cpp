#include "sgalign/geometry/registration.h"

#include <vector>

#include <gtest/gtest.h>

#include "sgalign/geometry/metrics/registration_metrics.h"
#include "sgalign/geometry/rigid_transform.h"
#include "sgalign/geometry/testing/synthetic_scenes.h"

namespace sgalign {
namespace {

SceneGraph OneObjectScene(std::string id, std::vector<Eigen::Vector3f> points) {
  SceneGraph g;
  g.scene_id = std::move(id);
  SceneObject o;
  o.id = 1;
  o.label = "object";
  o.points.xyz = std::move(points);
  g.objects.push_back(std::move(o));
  return g;
}

// The same L-shaped object sampled twice independently (different points, 3 mm noise), the
// second copy moved by a known random rigid transform.
struct LShapedPair {
  SceneGraph source, reference;
  Eigen::Matrix4f gt;
};
LShapedPair MakeLShapedPair(std::uint64_t seed) {
  SyntheticRng rng(seed);
  LShapedPair p;
  p.gt = RandomRigidTransform(rng, 2.F);
  p.source = OneObjectScene("src", SampleLShapedObject(2000.F, 0.003F, rng));
  p.reference = OneObjectScene("ref", TransformPoints(p.gt, SampleLShapedObject(2000.F, 0.003F, rng)));
  return p;
}

TEST(RegisterFromObjectMatches, RecoversTheTransformOfANonSymmetricObject) {
  for (std::uint64_t seed : {101U, 202U, 303U}) {
    const LShapedPair p = MakeLShapedPair(seed);
    const std::vector<ObjectMatch> matches = {{1, 1}};
    const auto r = RegisterFromObjectMatches(p.source, p.reference, matches, RegistrationConfig{});
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    ASSERT_TRUE(r->success) << "seed " << seed << ": " << r->failure_reason;
    EXPECT_LT(RelativeRotationErrorDeg(r->transform, p.gt), 1.0) << "seed " << seed;
    EXPECT_LT(RelativeTranslationErrorCm(r->transform, p.gt), 2.0) << "seed " << seed;
    EXPECT_GT(r->fitness, 0.8F);
    EXPECT_GT(r->inliers, 10);
  }
}

TEST(RegisterFromObjectMatches, WorksWithoutIcpAndWithPclRansac) {
  const LShapedPair p = MakeLShapedPair(404);
  const std::vector<ObjectMatch> matches = {{1, 1}};
  RegistrationConfig cfg;
  cfg.refine_icp = false;
  cfg.estimator = RobustEstimator::kPclRansac;
  const auto r = RegisterFromObjectMatches(p.source, p.reference, matches, cfg);
  ASSERT_TRUE(r.ok());
  ASSERT_TRUE(r->success) << r->failure_reason;
  EXPECT_LT(RelativeRotationErrorDeg(r->transform, p.gt), 2.0);
  EXPECT_LT(RelativeTranslationErrorCm(r->transform, p.gt), 4.0);
}

TEST(RegisterFullClouds, RecoversTheTransformOfANonSymmetricObject) {
  const LShapedPair p = MakeLShapedPair(505);
  const auto r = RegisterFullClouds(p.source.objects[0].points, p.reference.objects[0].points,
                                    RegistrationConfig{});
  ASSERT_TRUE(r.ok());
  ASSERT_TRUE(r->success) << r->failure_reason;
  EXPECT_LT(RelativeRotationErrorDeg(r->transform, p.gt), 1.0);
  EXPECT_LT(RelativeTranslationErrorCm(r->transform, p.gt), 2.0);
}

TEST(RegisterFromObjectMatches, PureNoiseIsReportedAsAFailureNotATransform) {
  SyntheticRng rng(7);
  std::vector<Eigen::Vector3f> a;
  std::vector<Eigen::Vector3f> b;
  for (int i = 0; i < 3000; ++i) a.emplace_back(rng.Uniform(0, 1), rng.Uniform(0, 1), rng.Uniform(0, 1));
  for (int i = 0; i < 3000; ++i) b.emplace_back(rng.Uniform(0, 1), rng.Uniform(0, 1), rng.Uniform(0, 1));
  const std::vector<ObjectMatch> matches = {{1, 1}};
  const auto r = RegisterFromObjectMatches(OneObjectScene("a", a), OneObjectScene("b", b), matches,
                                           RegistrationConfig{});
  ASSERT_TRUE(r.ok());
  EXPECT_FALSE(r->success);
  EXPECT_FALSE(r->failure_reason.empty());
  EXPECT_TRUE(r->transform.isIdentity());
}

TEST(RegisterCorrespondences, TwoCorrespondencesAreTooWeakEvidence) {
  const std::vector<PointCorrespondence> c = {{{0, 0, 0}, {1, 0, 0}, 1.F}, {{1, 0, 0}, {2, 0, 0}, 1.F}};
  const std::vector<Eigen::Vector3f> pts = {{0, 0, 0}, {1, 0, 0}};
  const RegistrationResult r = RegisterCorrespondences(c, pts, pts, RegistrationConfig{});
  EXPECT_FALSE(r.success);
  EXPECT_EQ(r.correspondences, 2);
  EXPECT_NE(r.failure_reason.find("too few point correspondences"), std::string::npos);
  EXPECT_TRUE(r.transform.isIdentity());
}

TEST(RegisterCorrespondences, CollinearInliersAreTooWeakEvidence) {
  // 30 exact correspondences on one line: any rotation about the line fits them.
  std::vector<PointCorrespondence> c;
  std::vector<Eigen::Vector3f> pts;
  for (int i = 0; i < 30; ++i) {
    const Eigen::Vector3f p(0.05F * static_cast<float>(i), 0.001F * static_cast<float>(i % 2), 0);
    c.push_back({p, p, 1.F});
    pts.push_back(p);
  }
  const RegistrationResult r = RegisterCorrespondences(c, pts, pts, RegistrationConfig{});
  EXPECT_FALSE(r.success);
}

TEST(RegisterFromObjectMatches, NoMatchesIsAFailureWithAReason) {
  const LShapedPair p = MakeLShapedPair(1);
  const auto r = RegisterFromObjectMatches(p.source, p.reference, {}, RegistrationConfig{});
  ASSERT_TRUE(r.ok());
  EXPECT_FALSE(r->success);
  EXPECT_EQ(r->failure_reason, "no object matches");
}

TEST(RegisterFromObjectMatches, AnUnknownObjectIdIsAnInvalidArgument) {
  const LShapedPair p = MakeLShapedPair(1);
  const std::vector<ObjectMatch> matches = {{1, 1}, {1, 42}};
  const auto r = RegisterFromObjectMatches(p.source, p.reference, matches, RegistrationConfig{});
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("no object 42"), std::string::npos);
}

TEST(RegisterFromObjectMatches, AnInvalidConfigurationIsAnInvalidArgument) {
  const LShapedPair p = MakeLShapedPair(1);
  RegistrationConfig cfg;
  cfg.ransac.confidence = 1.5;
  const std::vector<ObjectMatch> matches = {{1, 1}};
  const auto r = RegisterFromObjectMatches(p.source, p.reference, matches, cfg);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("confidence"), std::string::npos);
}

// A small furnished room cut into two overlapping sub-scenes, each moved by a random yaw and
// translation; ground-truth anchors as object matches (the paper's registration with GT nodes).
TEST(RegisterFromObjectMatches, RegistersTwoMovedSubScenesFromGroundTruthAnchors) {
  SyntheticRoomConfig room_cfg;
  room_cfg.width = 6.F;
  room_cfg.depth = 4.F;
  room_cfg.furniture = 16;
  room_cfg.seed = 5;
  const SceneGraph room = MakeSyntheticRoom(room_cfg);
  const SyntheticPair pair = MakeSyntheticPair(room, room_cfg.width, SyntheticPairConfig{});
  ASSERT_GE(pair.anchors.size(), 5U);
  const auto r = RegisterFromObjectMatches(pair.source, pair.reference, pair.anchors, RegistrationConfig{});
  ASSERT_TRUE(r.ok());
  ASSERT_TRUE(r->success) << r->failure_reason;
  EXPECT_LT(RelativeRotationErrorDeg(r->transform, pair.gt), 1.0);
  EXPECT_LT(RelativeTranslationErrorCm(r->transform, pair.gt), 2.0);
  EXPECT_LT(GroundTruthRmse(pair.overlap_source_points, r->transform, pair.gt), 0.2);
}

TEST(CheckFullCloudOverlap, ReportsBothDecisionValuesForAnOverlappingPair) {
  const LShapedPair p = MakeLShapedPair(606);
  FullCloudOverlapConfig overlap;
  overlap.threshold = 0.05F;
  const auto r = CheckFullCloudOverlap(p.source.objects[0].points, p.reference.objects[0].points,
                                       RegistrationConfig{}, overlap);
  ASSERT_TRUE(r.ok());
  ASSERT_TRUE(r->registration.success);
  EXPECT_TRUE(r->overlapping);
  EXPECT_FLOAT_EQ(r->value, r->inlier_ratio);
  EXPECT_GT(r->mean_match_score, 0.F);
  EXPECT_LE(r->mean_match_score, 1.F);
}

}  // namespace
}  // namespace sgalign
