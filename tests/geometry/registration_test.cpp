#include "sgalign/geometry/registration.h"

#include <optional>
#include <vector>

#include <gtest/gtest.h>

#include "sgalign/geometry/metrics/registration_metrics.h"
#include "sgalign/geometry/rigid_transform.h"
#include "tests/support/synthetic_scenes.h"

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
LShapedPair MakeLShapedPair(std::uint64_t seed, float density = 2000.F) {
  SyntheticRng rng(seed);
  LShapedPair p;
  p.gt = RandomRigidTransform(rng, 2.F);
  p.source = OneObjectScene("src", SampleLShapedObject(density, 0.003F, rng));
  p.reference =
      OneObjectScene("ref", TransformPoints(p.gt, SampleLShapedObject(density, 0.003F, rng)));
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
  const LShapedPair p = MakeLShapedPair(404, 800.F);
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
  const LShapedPair p = MakeLShapedPair(505, 800.F);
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
  for (int i = 0; i < 3000; ++i)
    a.emplace_back(rng.Uniform(0, 1), rng.Uniform(0, 1), rng.Uniform(0, 1));
  for (int i = 0; i < 3000; ++i)
    b.emplace_back(rng.Uniform(0, 1), rng.Uniform(0, 1), rng.Uniform(0, 1));
  const std::vector<ObjectMatch> matches = {{1, 1}};
  const auto r = RegisterFromObjectMatches(OneObjectScene("a", a), OneObjectScene("b", b), matches,
                                           RegistrationConfig{});
  ASSERT_TRUE(r.ok());
  EXPECT_FALSE(r->success);
  EXPECT_FALSE(r->failure_reason.empty());
  EXPECT_TRUE(r->transform.isIdentity());
}

TEST(RegisterCorrespondences, TwoCorrespondencesAreTooWeakEvidence) {
  const std::vector<PointCorrespondence> c = {{{0, 0, 0}, {1, 0, 0}, 1.F},
                                              {{1, 0, 0}, {2, 0, 0}, 1.F}};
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
  const auto r =
      RegisterFromObjectMatches(pair.source, pair.reference, pair.anchors, RegistrationConfig{});
  ASSERT_TRUE(r.ok());
  ASSERT_TRUE(r->success) << r->failure_reason;
  EXPECT_LT(RelativeRotationErrorDeg(r->transform, pair.gt), 1.0);
  EXPECT_LT(RelativeTranslationErrorCm(r->transform, pair.gt), 2.0);
  EXPECT_LT(GroundTruthRmse(pair.overlap_source_points, r->transform, pair.gt), 0.2);
}

TEST(RegisterFromObjectMatches, HandsBackThePutativeCorrespondencesTheFitSaw) {
  const LShapedPair p = MakeLShapedPair(404, 800.F);
  const std::vector<ObjectMatch> matches = {{1, 1}};
  std::vector<PointCorrespondence> putative = {{}, {}};  // stale content is replaced
  const auto r = RegisterFromObjectMatches(p.source, p.reference, matches, RegistrationConfig{},
                                           std::nullopt, &putative);
  ASSERT_TRUE(r.ok());
  ASSERT_TRUE(r->success) << r->failure_reason;
  EXPECT_EQ(static_cast<int>(putative.size()), r->correspondences);
  // Two samplings of one object: well above the paper's FMR bar of 5 % inliers at 10 cm.
  EXPECT_GT(InlierRatio(putative, p.gt), 0.3);

  const auto none = RegisterFromObjectMatches(p.source, p.reference, {}, RegistrationConfig{},
                                              std::nullopt, &putative);
  ASSERT_TRUE(none.ok());
  EXPECT_TRUE(putative.empty());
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

TEST(CheckFullCloudOverlap, IsOverlappingOnlyStrictlyAboveTheThresholdAndKeepsTheCorrespondences) {
  const LShapedPair p = MakeLShapedPair(606, 800.F);
  std::vector<PointCorrespondence> putative;
  const auto first =
      CheckFullCloudOverlap(p.source.objects[0].points, p.reference.objects[0].points,
                            RegistrationConfig{}, {}, &putative);
  ASSERT_TRUE(first.ok());
  ASSERT_TRUE(first->registration.success);
  EXPECT_EQ(static_cast<int>(putative.size()), first->registration.correspondences);
  FullCloudOverlapConfig at_value;
  at_value.threshold = first->value;  // the same deterministic run: value == threshold
  const auto second = CheckFullCloudOverlap(
      p.source.objects[0].points, p.reference.objects[0].points, RegistrationConfig{}, at_value);
  ASSERT_TRUE(second.ok());
  EXPECT_FLOAT_EQ(second->value, first->value);
  EXPECT_FALSE(second->overlapping);
}

TEST(IsPlanarObject, FlatPatchesArePlanarAndSolidsAreNot) {
  SyntheticRng rng(21);
  SceneObject wall;
  wall.points.xyz = SamplePlanarPatch({0, 0, 0}, {3, 0, 0}, {0, 0, 2.5F}, 200.F, 0.005F, rng);
  EXPECT_TRUE(IsPlanarObject(wall, 0.015F));
  EXPECT_FALSE(IsPlanarObject(wall, 0.F));  // disabled
  SceneObject solid;
  solid.points.xyz = SampleLShapedObject(500.F, 0.003F, rng);
  EXPECT_FALSE(IsPlanarObject(solid, 0.015F));
  SceneObject two;
  two.points.xyz = {{0, 0, 0}, {1, 1, 1}};
  EXPECT_TRUE(IsPlanarObject(two, 0.015F));
}

TEST(RegisterFromObjectFeatures, GivesTheSameResultAsComputingTheDescriptorsInTheCall) {
  const LShapedPair p = MakeLShapedPair(505, 800.F);
  const std::vector<ObjectMatch> matches = {{1, 1}};
  RegistrationConfig cfg;
  cfg.refine_icp = false;
  ObjectFeatures src;
  ObjectFeatures ref;
  src.emplace(1, ComputeFpfhFeatures(p.source.objects[0].points.xyz, cfg.features));
  ref.emplace(1, ComputeFpfhFeatures(p.reference.objects[0].points.xyz, cfg.features));
  const auto given = RegisterFromObjectFeatures(p.source, p.reference, matches, src, ref, cfg);
  const auto computed = RegisterFromObjectMatches(p.source, p.reference, matches, cfg);
  ASSERT_TRUE(given.ok());
  ASSERT_TRUE(computed.ok());
  ASSERT_TRUE(given->success) << given->failure_reason;
  EXPECT_EQ(given->correspondences, computed->correspondences);
  EXPECT_EQ(given->inliers, computed->inliers);
  EXPECT_TRUE(given->transform.isApprox(computed->transform, 1e-6F));
  EXPECT_LT(RelativeRotationErrorDeg(given->transform, p.gt), 2.0);  // no ICP

  const auto missing = RegisterFromObjectFeatures(p.source, p.reference, matches, src, {}, cfg);
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.status().code(), StatusCode::kInvalidArgument);
}

// A wall and a solid object, both matched: the first attempt describes the solid only and
// registers; the wall's points still take part (ICP, fitness). With nothing but the wall, the
// first attempt has no correspondences and the wall is described after all.
TEST(RegisterFromObjectMatches, DescribesPlanarObjectsOnlyWhenTheRestFails) {
  SyntheticRng rng(33);
  const Eigen::Matrix4f gt = YawTranslationTransform(0.5F, {1, 0, 0});
  SceneObject wall;
  wall.id = 1;
  wall.points.xyz = SamplePlanarPatch({-2, 2, 0}, {4, 0, 0}, {0, 0, 2.5F}, 200.F, 0.003F, rng);
  SceneObject solid;
  solid.id = 2;
  solid.points.xyz = SampleLShapedObject(800.F, 0.003F, rng);
  SceneGraph src;
  src.scene_id = "src";
  src.objects = {wall, solid};
  SceneGraph ref = src;
  ref.scene_id = "ref";
  for (SceneObject& o : ref.objects) o.points.xyz = TransformPoints(gt, o.points.xyz);

  const std::vector<ObjectMatch> both = {{1, 1}, {2, 2}};
  ObjectRegistrationDetail detail;
  const auto r =
      RegisterFromObjectMatches(src, ref, both, RegistrationConfig{}, std::nullopt, &detail);
  ASSERT_TRUE(r.ok());
  ASSERT_TRUE(r->success) << r->failure_reason;
  EXPECT_LT(RelativeRotationErrorDeg(r->transform, gt), 1.0);
  EXPECT_FALSE(detail.planar_fallback);
  EXPECT_EQ(detail.described_source, std::vector<std::int32_t>{2});
  EXPECT_EQ(detail.described_reference, std::vector<std::int32_t>{2});

  const std::vector<ObjectMatch> wall_only = {{1, 1}};
  const auto w =
      RegisterFromObjectMatches(src, ref, wall_only, RegistrationConfig{}, std::nullopt, &detail);
  ASSERT_TRUE(w.ok());
  EXPECT_TRUE(detail.planar_fallback);
  EXPECT_EQ(detail.described_source, std::vector<std::int32_t>{1});
  EXPECT_GT(detail.putative.size(), 100U);

  RegistrationConfig at_once;
  at_once.planar_object_thickness = 0.F;
  const auto all = RegisterFromObjectMatches(src, ref, both, at_once, std::nullopt, &detail);
  ASSERT_TRUE(all.ok());
  EXPECT_FALSE(detail.planar_fallback);
  EXPECT_EQ(detail.described_source, (std::vector<std::int32_t>{1, 2}));
}

}  // namespace
}  // namespace sgalign

namespace sgalign {
namespace {

// A coarse transform 8 cm and 3 degrees off the truth, as object centres give.
Eigen::Matrix4f CoarseOf(const Eigen::Matrix4f& gt) {
  return gt * YawTranslationTransform(0.05F, {0.08F, 0.F, 0.F});
}

// The judge of ReconcileWithCoarse: the source cloud as one object against the reference.
RegistrationJudge Judge(const std::vector<Eigen::Vector3f>& src,
                        const std::vector<Eigen::Vector3f>& ref) {
  RegistrationJudge j;
  j.source_objects.emplace_back(src);
  j.reference = ref;
  return j;
}

TEST(ReconcileWithCoarse, KeepsAPointFitThatAgreesWithTheCoarseTransform) {
  const LShapedPair p = MakeLShapedPair(404);
  const RegistrationConfig config;
  auto fit =
      RegisterFromObjectMatches(p.source, p.reference, std::vector<ObjectMatch>{{1, 1}}, config);
  ASSERT_TRUE(fit.ok() && fit->success);
  const RegistrationResult r =
      ReconcileWithCoarse(*fit, CoarseOf(p.gt), p.source.objects[0].points.xyz,
                          p.reference.objects[0].points.xyz, config, {});
  EXPECT_TRUE(r.success);
  EXPECT_TRUE(r.verified);
  EXPECT_EQ(r.seed, RegistrationSeed::kPointFit);
  EXPECT_TRUE(r.transform.isApprox(fit->transform));
  EXPECT_TRUE(r.coarse_transform.isApprox(CoarseOf(p.gt)));
}

TEST(ReconcileWithCoarse, RefinesFromTheCoarseTransformWhenThePointFitFails) {
  const LShapedPair p = MakeLShapedPair(505);
  const RegistrationConfig config;
  RegistrationResult failed;
  failed.failure_reason = "too few inliers";
  const RegistrationResult r =
      ReconcileWithCoarse(failed, CoarseOf(p.gt), p.source.objects[0].points.xyz,
                          p.reference.objects[0].points.xyz, config, {});
  ASSERT_TRUE(r.success) << r.failure_reason;
  EXPECT_EQ(r.seed, RegistrationSeed::kCoarseIcp);
  EXPECT_LT(RelativeRotationErrorDeg(r.transform, p.gt), 1.0);
  EXPECT_LT(RelativeTranslationErrorCm(r.transform, p.gt), 2.0);
  EXPECT_GT(r.fitness, 0.5F);
}

TEST(ReconcileWithCoarse, TakesTheUnverifiedFitOverAWrongOneAndReportsAFailureWhenNothingFits) {
  const LShapedPair p = MakeLShapedPair(606);
  const RegistrationConfig config;
  // A point fit far from the coarse transform disagrees; the unverified fit is asked next.
  RegistrationResult far;
  far.success = true;
  far.transform = p.gt * YawTranslationTransform(1.F, {1.F, 0.F, 0.F});
  int asked = 0;
  const auto unverified = [&] {
    ++asked;
    RegistrationResult u;
    u.success = true;
    u.transform = p.gt;
    return u;
  };
  const auto& src = p.source.objects[0].points.xyz;
  const auto& ref = p.reference.objects[0].points.xyz;
  const RegistrationResult r = ReconcileWithCoarse(
      far, CoarseOf(p.gt), src, ref, config, {},
      {.without_prior = nullptr, .unverified = unverified, .full_cloud = nullptr}, Judge(src, ref));
  EXPECT_EQ(asked, 1);
  ASSERT_TRUE(r.success);
  EXPECT_EQ(r.seed, RegistrationSeed::kUnverifiedFit);
  EXPECT_TRUE(r.transform.isApprox(p.gt));
  // A wrong unverified fit loses to ICP from a right coarse transform.
  const auto wrong = [&] {
    RegistrationResult u;
    u.success = true;
    u.transform = p.gt * YawTranslationTransform(2.F, {0.5F, 0.5F, 0.F});
    return u;
  };
  const RegistrationResult icp = ReconcileWithCoarse(
      far, CoarseOf(p.gt), src, ref, config, {},
      {.without_prior = nullptr, .unverified = wrong, .full_cloud = nullptr}, Judge(src, ref));
  ASSERT_TRUE(icp.success);
  EXPECT_EQ(icp.seed, RegistrationSeed::kCoarseIcp);
  EXPECT_LT(RelativeRotationErrorDeg(icp.transform, p.gt), 1.0);
  // A coarse transform of another place: ICP finds no overlap, and the result says why.
  RegistrationResult failed;
  failed.failure_reason = "too few inliers";
  const Eigen::Matrix4f elsewhere = YawTranslationTransform(0.F, {50.F, 50.F, 0.F});
  const RegistrationResult none =
      ReconcileWithCoarse(failed, elsewhere, p.source.objects[0].points.xyz,
                          p.reference.objects[0].points.xyz, config, {});
  EXPECT_FALSE(none.success);
  EXPECT_NE(none.failure_reason.find("too few inliers"), std::string::npos) << none.failure_reason;
  EXPECT_NE(none.failure_reason.find("ICP from the coarse transform"), std::string::npos);
}

TEST(ReconcileWithCoarse, FitsTheVerifiedPairsWithoutThePriorWhenTheCoarseTransformIsWrong) {
  const LShapedPair p = MakeLShapedPair(707);
  const RegistrationConfig config;
  // The centres gave a transform turned half a turn (a compact overlap of a symmetric room): the
  // fit gated by it fails, ICP from it finds nothing, and the same pairs without the prior fit.
  RegistrationResult failed;
  failed.failure_reason = "too few inliers";
  const Eigen::Matrix4f flipped = p.gt * YawTranslationTransform(3.1F, {0.F, 0.F, 0.F});
  int asked_without = 0;
  int asked_unverified = 0;
  CoarseFallbacks fallbacks;
  fallbacks.without_prior = [&] {
    ++asked_without;
    RegistrationResult u;
    u.success = true;
    u.transform = p.gt;
    return u;
  };
  fallbacks.unverified = [&] {
    ++asked_unverified;
    return RegistrationResult{};  // failed
  };
  const auto& src = p.source.objects[0].points.xyz;
  const auto& ref = p.reference.objects[0].points.xyz;
  const RegistrationResult r =
      ReconcileWithCoarse(failed, flipped, src, ref, config, {}, fallbacks, Judge(src, ref));
  EXPECT_EQ(asked_without, 1);
  EXPECT_EQ(asked_unverified, 1);
  ASSERT_TRUE(r.success) << r.failure_reason;
  EXPECT_EQ(r.seed, RegistrationSeed::kPointFitWithoutPrior);
  EXPECT_TRUE(r.verified);
  EXPECT_TRUE(r.transform.isApprox(p.gt));
  EXPECT_TRUE(r.coarse_transform.isApprox(flipped));
}

TEST(ReconcileWithCoarse, AnAgreeingPointFitInAWrongOptimumLosesToIcpFromTheCoarseTransform) {
  const LShapedPair p = MakeLShapedPair(808);
  const RegistrationConfig config;
  // 3 degrees and 0.3 m off: within the agreement bounds, weak (fitness 0), and the scenes fit
  // ICP's result better.
  RegistrationResult near;
  near.success = true;
  near.transform = p.gt * YawTranslationTransform(0.05F, {0.3F, 0.F, 0.F});
  int asked = 0;
  CoarseFallbacks fallbacks;
  fallbacks.unverified = [&] {
    ++asked;
    return RegistrationResult{};
  };
  const auto& src = p.source.objects[0].points.xyz;
  const auto& ref = p.reference.objects[0].points.xyz;
  const RegistrationResult r =
      ReconcileWithCoarse(near, CoarseOf(p.gt), src, ref, config, {}, fallbacks, Judge(src, ref));
  EXPECT_EQ(asked, 0);  // an agreeing fit needs no fallback
  ASSERT_TRUE(r.success) << r.failure_reason;
  EXPECT_EQ(r.seed, RegistrationSeed::kCoarseIcp);
  EXPECT_LT(RelativeRotationErrorDeg(r.transform, p.gt), 1.0);
  EXPECT_LT(RelativeTranslationErrorCm(r.transform, p.gt), 3.0);
  // With a fitness at the recheck bound it is kept as it is, without the comparison.
  near.fitness = CoarseSeedConfig{}.recheck_below_fitness;
  const RegistrationResult unchecked =
      ReconcileWithCoarse(near, CoarseOf(p.gt), src, ref, config, {}, fallbacks, Judge(src, ref));
  EXPECT_EQ(unchecked.seed, RegistrationSeed::kPointFit);
  EXPECT_TRUE(unchecked.transform.isApprox(near.transform));
  near.fitness = 0.F;
  // The same fit exactly right is kept.
  near.transform = p.gt;
  const RegistrationResult kept =
      ReconcileWithCoarse(near, CoarseOf(p.gt), src, ref, config, {}, fallbacks, Judge(src, ref));
  ASSERT_TRUE(kept.success);
  EXPECT_EQ(kept.seed, RegistrationSeed::kPointFit);
}

TEST(ReconcileWithCoarse, AsksTheWholeCloudsOnlyWithoutAStrongNodeMatchEstimate) {
  const LShapedPair p = MakeLShapedPair(909);
  const RegistrationConfig config;
  const auto& src = p.source.objects[0].points.xyz;
  const auto& ref = p.reference.objects[0].points.xyz;
  int asked = 0;
  Eigen::Matrix4f whole = p.gt;
  bool whole_succeeds = true;
  CoarseFallbacks fallbacks;
  fallbacks.full_cloud = [&] {
    ++asked;
    RegistrationResult u;
    u.success = whole_succeeds;
    u.failure_reason = whole_succeeds ? "" : "too few inliers in the whole clouds";
    if (whole_succeeds) u.transform = whole;
    return u;
  };
  // A strong agreeing point fit is kept without asking.
  RegistrationResult strong;
  strong.success = true;
  strong.transform = p.gt;
  strong.fitness = CoarseSeedConfig{}.recheck_below_fitness;
  const RegistrationResult kept =
      ReconcileWithCoarse(strong, CoarseOf(p.gt), src, ref, config, {}, fallbacks, Judge(src, ref));
  EXPECT_EQ(asked, 0);
  EXPECT_EQ(kept.seed, RegistrationSeed::kPointFit);

  // Nothing from the node matches (fit failed, coarse transform of another place): the whole
  // clouds' transform is taken.
  RegistrationResult failed;
  failed.failure_reason = "too few inliers";
  const Eigen::Matrix4f elsewhere = YawTranslationTransform(0.F, {50.F, 50.F, 0.F});
  const RegistrationResult rescued =
      ReconcileWithCoarse(failed, elsewhere, src, ref, config, {}, fallbacks, Judge(src, ref));
  EXPECT_EQ(asked, 1);
  ASSERT_TRUE(rescued.success) << rescued.failure_reason;
  EXPECT_EQ(rescued.seed, RegistrationSeed::kFullCloud);
  EXPECT_TRUE(rescued.verified);
  EXPECT_TRUE(rescued.transform.isApprox(p.gt));

  // A weak but right agreeing fit: the whole clouds are asked, but their equally right (or a
  // wrong) transform does not beat it by the margin.
  RegistrationResult weak = strong;
  weak.fitness = 0.F;
  const RegistrationResult tie =
      ReconcileWithCoarse(weak, CoarseOf(p.gt), src, ref, config, {}, fallbacks, Judge(src, ref));
  EXPECT_EQ(asked, 2);
  EXPECT_EQ(tie.seed, RegistrationSeed::kPointFit);
  whole = p.gt * YawTranslationTransform(3.F, {1.F, 0.F, 0.F});
  const RegistrationResult wrong_whole =
      ReconcileWithCoarse(weak, CoarseOf(p.gt), src, ref, config, {}, fallbacks, Judge(src, ref));
  EXPECT_EQ(wrong_whole.seed, RegistrationSeed::kPointFit);
  EXPECT_TRUE(wrong_whole.transform.isApprox(p.gt));

  // Everything fails: the reason names the whole clouds too.
  whole_succeeds = false;
  const RegistrationResult none =
      ReconcileWithCoarse(failed, elsewhere, src, ref, config, {}, fallbacks, Judge(src, ref));
  EXPECT_FALSE(none.success);
  EXPECT_NE(none.failure_reason.find("full-cloud registration failed"), std::string::npos)
      << none.failure_reason;
}

}  // namespace
}  // namespace sgalign
