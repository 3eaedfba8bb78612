// Change detection's classification (change_detection.h) on constructed scenes with a known
// answer: a room scanned twice, sampled independently, the rescan in its own frame, with one
// object moved, one removed, one added and one relabelled.
#include "sgalign/pipeline/change_detection.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "sgalign/geometry/metrics/registration_metrics.h"
#include "sgalign/geometry/rigid_transform.h"
#include "tests/support/rescan_scenes.h"

namespace sgalign {
namespace {

Eigen::Matrix4f Pose(float x, float y, float z, float yaw = 0.F) {
  return YawTranslationTransform(yaw, Eigen::Vector3f(x, y, z));
}

struct Fixture {
  SceneGraph reference;
  SceneGraph rescan;
  Eigen::Matrix4f truth = Eigen::Matrix4f::Identity();  // rescan -> reference
  Eigen::Matrix4f motion = Eigen::Matrix4f::Identity();
};

Fixture MakeFixture() {
  SyntheticRescan s = MakeSyntheticRescan(Pose(1.7F, -2.4F, 0.05F, 2.1F));
  return {std::move(s.reference), std::move(s.rescan), s.rescan_to_reference, s.motion};
}

std::map<std::int32_t, const ObjectChange*> ByReference(const ChangeDetectionResult& r) {
  std::map<std::int32_t, const ObjectChange*> out;
  for (const ObjectChange& c : r.objects) {
    if (c.reference_id) out[*c.reference_id] = &c;
  }
  return out;
}

void ExpectTheKnownChanges(const ChangeDetectionResult& r, const Fixture& f) {
  ASSERT_TRUE(r.registered);
  const auto by_ref = ByReference(r);
  ASSERT_EQ(by_ref.size(), 7U);
  for (std::int32_t id : {1, 2, 3, 5}) {
    EXPECT_EQ(by_ref.at(id)->change, ChangeClass::kUnchanged) << "object " << id;
    EXPECT_EQ(by_ref.at(id)->rescan_id, id);
  }
  const ObjectChange& moved = *by_ref.at(4);
  EXPECT_EQ(moved.change, ChangeClass::kMoved);
  EXPECT_EQ(moved.rescan_id, 4);
  EXPECT_LT(RelativeRotationErrorDeg(moved.motion, f.motion), 2.0);
  const Eigen::Vector3f c(4.F, 2.F, 0.45F);
  EXPECT_LT((TransformPoint(moved.motion, c) - TransformPoint(f.motion, c)).norm(), 0.03F);
  EXPECT_NEAR(moved.motion_rotation_deg, 0.6 * 180.0 / 3.14159265, 2.0);

  EXPECT_EQ(by_ref.at(6)->change, ChangeClass::kRemoved);
  EXPECT_FALSE(by_ref.at(6)->rescan_id.has_value());

  const ObjectChange& relabelled = *by_ref.at(7);
  EXPECT_EQ(relabelled.change, ChangeClass::kRelabelled);
  EXPECT_EQ(relabelled.rescan_id, 7);
  EXPECT_EQ(relabelled.reference_label, "pillow");
  EXPECT_EQ(relabelled.rescan_label, "cushion");

  ASSERT_EQ(r.objects.size(), 8U);
  const ObjectChange& added = r.objects.back();
  EXPECT_EQ(added.change, ChangeClass::kAdded);
  EXPECT_EQ(added.rescan_id, 9);
  EXPECT_FALSE(added.reference_id.has_value());

  EXPECT_EQ(r.counts.unchanged, 4);
  EXPECT_EQ(r.counts.moved, 1);
  EXPECT_EQ(r.counts.removed, 1);
  EXPECT_EQ(r.counts.added, 1);
  EXPECT_EQ(r.counts.relabelled, 1);
}

TEST(ChangeDetectionTest, ClassifiesAMovedARemovedAnAddedAndARelabelledObject) {
  const Fixture f = MakeFixture();
  auto r = ClassifyObjectChanges(f.reference, f.rescan, f.truth, {}, ChangeDetectionConfig{});
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  ExpectTheKnownChanges(*r, f);
}

TEST(ChangeDetectionTest, RefinesAnInexactRegistrationOnTheObjectsInPlace) {
  const Fixture f = MakeFixture();
  // 12 cm and 2 degrees off: objects would look moved or gone under it.
  const Eigen::Matrix4f off = Pose(0.1F, -0.07F, 0.F, 0.035F) * f.truth;
  auto r = ClassifyObjectChanges(f.reference, f.rescan, off, {}, ChangeDetectionConfig{});
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  ExpectTheKnownChanges(*r, f);
  EXPECT_LT(RelativeTranslationErrorCm(r->transform, f.truth), 1.5);
  EXPECT_LT(RelativeRotationErrorDeg(r->transform, f.truth), 0.3);

  // Without the refinement the same transform does not give the known answer.
  ChangeDetectionConfig plain;
  plain.refine_rounds = 0;
  auto unrefined = ClassifyObjectChanges(f.reference, f.rescan, off, {}, plain);
  ASSERT_TRUE(unrefined.ok());
  EXPECT_LT(unrefined->counts.unchanged, 4)
      << unrefined->counts.moved << " moved, " << unrefined->counts.removed << " removed";
}

TEST(ChangeDetectionTest, ARegistrationBiasedByTheMovedObjectIsRefined) {
  // The rescan registered by the mean offset of the centres of same-label objects, the moved one
  // included (as a naive registration would): off by about a fifth of that object's push.
  Eigen::Matrix4f t = Eigen::Matrix4f::Identity();
  t.block<3, 1>(0, 3) = Eigen::Vector3f(1.5F, -2.F, 0.1F);
  const SyntheticRescan s =
      MakeSyntheticRescan(t, 11, 12, Eigen::Vector3f(-0.25F, 0.15F, 0.F), 0.3F);
  Eigen::Vector3f offset = Eigen::Vector3f::Zero();
  int pairs = 0;
  for (const SceneObject& a : s.rescan.objects) {
    for (const SceneObject& b : s.reference.objects) {
      if (a.label != b.label) continue;
      offset += Centroid(b.points.xyz) - Centroid(a.points.xyz);
      ++pairs;
    }
  }
  Eigen::Matrix4f biased = Eigen::Matrix4f::Identity();
  biased.block<3, 1>(0, 3) = offset / static_cast<float>(pairs);
  ASSERT_GT(RelativeTranslationErrorCm(biased, t), 3.0);
  auto r = ClassifyObjectChanges(s.reference, s.rescan, biased, {}, {});
  ASSERT_TRUE(r.ok());
  EXPECT_LT(RelativeTranslationErrorCm(r->transform, t), 1.5);
  EXPECT_EQ(r->counts.unchanged, 4);
  EXPECT_EQ(r->counts.moved, 1);
  EXPECT_EQ(r->counts.removed, 1);
  EXPECT_EQ(r->counts.added, 1);
  EXPECT_EQ(r->counts.relabelled, 1);
}

TEST(ChangeDetectionTest, AMovedObjectOfAnotherLabelNeedsTheModelsSimilarity) {
  Fixture f = MakeFixture();
  for (SceneObject& o : f.rescan.objects) {
    if (o.id == 4) o.label = "couch";
  }
  ChangeDetectionConfig config;
  auto without = ClassifyObjectChanges(f.reference, f.rescan, f.truth, {}, config);
  ASSERT_TRUE(without.ok());
  EXPECT_EQ(ByReference(*without).at(4)->change, ChangeClass::kRemoved);

  const ObjectSimilarity similar = [](std::int32_t s, std::int32_t r) -> std::optional<float> {
    if (s == 4 && r == 4) return 0.9F;
    return 0.1F;
  };
  auto with = ClassifyObjectChanges(f.reference, f.rescan, f.truth, similar, config);
  ASSERT_TRUE(with.ok());
  const ObjectChange& c = *ByReference(*with).at(4);
  EXPECT_EQ(c.change, ChangeClass::kMoved);
  EXPECT_EQ(c.rescan_label, "couch");
  EXPECT_FLOAT_EQ(c.similarity, 0.9F);
}

TEST(ChangeDetectionTest, AnUnchangedRescanHasOnlyUnchangedObjects) {
  const SceneGraph reference = MakeSyntheticRescanRoom(21);
  const Eigen::Matrix4f truth = Pose(-3.F, 1.F, 0.F, -1.2F);
  const SceneGraph again =
      MovedSceneGraph(MakeSyntheticRescanRoom(22), InverseRigidTransform(truth));
  auto r = ClassifyObjectChanges(reference, again, truth, {}, {});
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->counts.unchanged, static_cast<int>(reference.objects.size()));
  EXPECT_EQ(r->counts.moved + r->counts.removed + r->counts.added + r->counts.relabelled, 0);
}

TEST(ChangeDetectionTest, BadInputIsRefusedWithAClearError) {
  const Fixture f = MakeFixture();
  ChangeDetectionConfig bad;
  bad.in_place_min_agreement = 0.F;
  auto r = ClassifyObjectChanges(f.reference, f.rescan, f.truth, {}, bad);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("in_place_min_agreement"), std::string::npos);

  bad = {};
  bad.yaw_starts = 0;
  EXPECT_EQ(ValidateChangeDetectionConfig(bad).code(), StatusCode::kInvalidArgument);

  Eigen::Matrix4f nan = f.truth;
  nan(0, 3) = std::nanf("");
  EXPECT_EQ(ClassifyObjectChanges(f.reference, f.rescan, nan, {}, {}).status().code(),
            StatusCode::kInvalidArgument);

  SceneGraph graph_only = f.rescan;
  for (SceneObject& o : graph_only.objects) o.points = {};
  auto g = ClassifyObjectChanges(f.reference, graph_only, f.truth, {}, {});
  ASSERT_FALSE(g.ok());
  EXPECT_EQ(g.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(g.status().message().find("rescan"), std::string::npos);
}

}  // namespace
}  // namespace sgalign
