#include "sgalign/geometry/registration.h"

#include <limits>
#include <map>
#include <optional>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "sgalign/geometry/metrics/registration_metrics.h"
#include "sgalign/geometry/rigid_transform.h"
#include "sgalign/geometry/voxel_downsample.h"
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

// A wall (object 1, planar) and a solid object (2), the reference moved by a yaw and a shift.
struct WallAndSolidPair {
  SceneGraph src, ref;
  Eigen::Matrix4f gt;
};
WallAndSolidPair MakeWallAndSolidPair() {
  SyntheticRng rng(33);
  WallAndSolidPair p;
  p.gt = YawTranslationTransform(0.5F, {1, 0, 0});
  SceneObject wall;
  wall.id = 1;
  wall.points.xyz = SamplePlanarPatch({-2, 2, 0}, {4, 0, 0}, {0, 0, 2.5F}, 200.F, 0.003F, rng);
  SceneObject solid;
  solid.id = 2;
  solid.points.xyz = SampleLShapedObject(800.F, 0.003F, rng);
  p.src.scene_id = "src";
  p.src.objects = {wall, solid};
  p.ref = p.src;
  p.ref.scene_id = "ref";
  for (SceneObject& o : p.ref.objects) o.points.xyz = TransformPoints(p.gt, o.points.xyz);
  return p;
}

// A wall and a solid object, both matched: the first attempt describes the solid only and
// registers; the wall's points still take part (ICP, fitness). With nothing but the wall, the
// first attempt has no correspondences and the wall is described after all.
TEST(RegisterFromObjectMatches, DescribesPlanarObjectsOnlyWhenTheRestFails) {
  const WallAndSolidPair pair = MakeWallAndSolidPair();
  const SceneGraph& src = pair.src;
  const SceneGraph& ref = pair.ref;
  const Eigen::Matrix4f& gt = pair.gt;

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

// The same fit from a lookup (a per-scene cache's): asked only for what the fit uses, each
// object once per side, the planar wall not at all when the solid registers.
TEST(RegisterFromObjectDescriptors, AsksForWhatTheFitUsesAndEqualsComputingThem) {
  const WallAndSolidPair pair = MakeWallAndSolidPair();
  const SceneGraph& src = pair.src;
  const SceneGraph& ref = pair.ref;
  const RegistrationConfig config;
  const std::vector<ObjectMatch> both = {{1, 1}, {2, 2}};

  std::map<std::pair<bool, std::int32_t>, int> asked;
  ObjectFeatures kept_src;
  ObjectFeatures kept_ref;
  const DescriptorLookup lookup = [&](bool source, std::int32_t id) -> const LocalFeatures& {
    ++asked[{source, id}];
    ObjectFeatures& kept = source ? kept_src : kept_ref;
    const SceneGraph& scene = source ? src : ref;
    return kept
        .try_emplace(id, ComputeFpfhFeatures(scene.FindObject(id)->points.xyz, config.features))
        .first->second;
  };
  const auto looked_up = RegisterFromObjectDescriptors(src, ref, both, lookup, config);
  ASSERT_TRUE(looked_up.ok()) << looked_up.status().ToString();
  const auto computed = RegisterFromObjectMatches(src, ref, both, config);
  ASSERT_TRUE(computed.ok());
  ASSERT_TRUE(looked_up->success) << looked_up->failure_reason;
  EXPECT_TRUE(looked_up->transform.isApprox(computed->transform));
  EXPECT_EQ(looked_up->inliers, computed->inliers);
  EXPECT_EQ(asked.count({true, 1}), 0U) << "the wall is not described when the solid registers";
  EXPECT_EQ((asked[{true, 2}]), 1);
  EXPECT_EQ((asked[{false, 2}]), 1);
  // Ids are checked before any lookup.
  asked.clear();
  EXPECT_EQ(
      RegisterFromObjectDescriptors(src, ref, std::vector<ObjectMatch>{{2, 9}}, lookup, config)
          .status()
          .code(),
      StatusCode::kInvalidArgument);
  EXPECT_TRUE(asked.empty());
}

}  // namespace
}  // namespace sgalign

namespace sgalign {
namespace {

// A pose 8 cm and 3 degrees off the truth about gravity, as the pose search on samples leaves it.
Eigen::Matrix4f PoseNear(const Eigen::Matrix4f& gt) {
  return YawTranslationTransform(0.05F, {0.08F, -0.03F, 0.F}) * gt;
}

TEST(RegisterFromPose, RefinesAPoseOffByCentimetresOnTheMatchedObjectsPoints) {
  const RegistrationConfig config;
  for (std::uint64_t seed : {404U, 505U}) {
    const LShapedPair p = MakeLShapedPair(seed);
    auto r = RegisterFromPose(p.source, p.reference, std::vector<ObjectMatch>{{1, 1}},
                              PoseNear(p.gt), config, PoseFitConfig{});
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    ASSERT_TRUE(r->success) << r->failure_reason;
    EXPECT_EQ(r->seed, RegistrationSeed::kPoseIcp);
    EXPECT_TRUE(r->verified);
    EXPECT_TRUE(r->coarse_transform.isApprox(PoseNear(p.gt)));
    EXPECT_LT(RelativeRotationErrorDeg(r->transform, p.gt), 0.5) << seed;
    EXPECT_LT(RelativeTranslationErrorCm(r->transform, p.gt), 1.0) << seed;
    EXPECT_GT(r->fitness, 0.5F);
  }
}

TEST(RegisterFromPose, ItsSamplesPerObjectKeepThePoseWithinHalfADegreeAndACentimetre) {
  // One object of about 6,300 downsampled points: ICP on the default 256 / 1,024 of them.
  const RegistrationConfig config;
  const PoseFitConfig fit;
  for (std::uint64_t seed : {404U, 505U, 606U}) {
    const LShapedPair p = MakeLShapedPair(seed);
    ASSERT_GT(VoxelDownsample(p.source.FindObject(1)->points.xyz, config.icp.voxel_size).size(),
              4 * fit.reference_samples)
        << "the caps must bite";
    auto r = RegisterFromPose(p.source, p.reference, std::vector<ObjectMatch>{{1, 1}},
                              PoseNear(p.gt), config, fit);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    ASSERT_TRUE(r->success) << r->failure_reason;
    EXPECT_LT(RelativeRotationErrorDeg(r->transform, p.gt), 0.5) << seed;
    EXPECT_LT(RelativeTranslationErrorCm(r->transform, p.gt), 1.0) << seed;
  }
  PoseFitConfig none = fit;
  none.reference_samples = 0;
  const LShapedPair p = MakeLShapedPair(404);
  EXPECT_EQ(
      RegisterFromPose(p.source, p.reference, std::vector<ObjectMatch>{{1, 1}}, p.gt, config, none)
          .status()
          .code(),
      StatusCode::kInvalidArgument);
}

TEST(RegisterFromPose, RejectsAPoseTheMatchedPointsDoNotSupport) {
  const LShapedPair p = MakeLShapedPair(404);
  const RegistrationConfig config;
  const Eigen::Matrix4f far = YawTranslationTransform(0.F, {5.F, 0.F, 0.F}) * p.gt;
  auto r = RegisterFromPose(p.source, p.reference, std::vector<ObjectMatch>{{1, 1}}, far, config,
                            PoseFitConfig{});
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_FALSE(r->success);
  EXPECT_TRUE(r->transform.isIdentity());
  EXPECT_NE(r->failure_reason.find("fitness"), std::string::npos) << r->failure_reason;
  // No pair at all is no evidence either.
  auto none = RegisterFromPose(p.source, p.reference, std::vector<ObjectMatch>{}, p.gt, config,
                               PoseFitConfig{});
  ASSERT_TRUE(none.ok());
  EXPECT_FALSE(none->success);
}

TEST(RegisterFromPose, RefusesUnknownObjectsAndAPoseThatIsNotFinite) {
  const LShapedPair p = MakeLShapedPair(404);
  const RegistrationConfig config;
  EXPECT_EQ(RegisterFromPose(p.source, p.reference, std::vector<ObjectMatch>{{1, 9}}, p.gt, config,
                             PoseFitConfig{})
                .status()
                .code(),
            StatusCode::kInvalidArgument);
  Eigen::Matrix4f bad = p.gt;
  bad(0, 3) = std::numeric_limits<float>::infinity();
  EXPECT_EQ(RegisterFromPose(p.source, p.reference, std::vector<ObjectMatch>{{1, 1}}, bad, config,
                             PoseFitConfig{})
                .status()
                .code(),
            StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace sgalign
