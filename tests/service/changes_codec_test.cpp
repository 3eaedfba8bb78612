// Change detection's options and results between the API and the library (job_codec.h).
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "service/api/job_codec.h"

namespace sgalign::service {
namespace {

TEST(ChangesCodecTest, UnsetOptionsAreTheServiceDefaultsAndSetOnesAreKept) {
  auto defaults = ChangeDetectionOptionsFromProto(v1::ChangeDetectionOptions());
  ASSERT_TRUE(defaults.ok()) << defaults.status().ToString();
  const ChangeDetectionConfig d;
  EXPECT_EQ(defaults->config.moved_min_agreement, d.moved_min_agreement);
  EXPECT_EQ(defaults->config.refine_rounds, d.refine_rounds);
  EXPECT_EQ(defaults->registration.align.top_k, AlignOptions{}.top_k);

  v1::ChangeDetectionOptions p;
  p.set_agreement_tau(0.07F);
  p.set_in_place_min_agreement(0.4F);
  p.set_moved_min_gain(0.2F);
  p.set_min_motion_translation(0.1F);
  p.set_min_motion_rotation_deg(15.F);
  p.set_moved_min_agreement(0.55F);
  p.set_moved_min_similarity(0.25F);
  p.set_max_motion(1.5F);
  p.set_refine_rounds(0);
  p.mutable_registration()->set_inlier_threshold(0.05F);
  auto o = ChangeDetectionOptionsFromProto(p);
  ASSERT_TRUE(o.ok()) << o.status().ToString();
  EXPECT_FLOAT_EQ(o->config.agreement_tau, 0.07F);
  EXPECT_FLOAT_EQ(o->config.in_place_min_agreement, 0.4F);
  EXPECT_FLOAT_EQ(o->config.moved_min_gain, 0.2F);
  EXPECT_FLOAT_EQ(o->config.min_motion_translation, 0.1F);
  EXPECT_FLOAT_EQ(o->config.min_motion_rotation_deg, 15.F);
  EXPECT_FLOAT_EQ(o->config.moved_min_agreement, 0.55F);
  EXPECT_FLOAT_EQ(o->config.moved_min_similarity, 0.25F);
  EXPECT_FLOAT_EQ(o->config.max_motion, 1.5F);
  EXPECT_EQ(o->config.refine_rounds, 0);
  EXPECT_FLOAT_EQ(o->registration.inlier_threshold, 0.05F);
}

TEST(ChangesCodecTest, AnOptionOutOfRangeIsInvalidArgumentNamingIt) {
  const auto expect_named = [](v1::ChangeDetectionOptions p, const std::string& name) {
    auto o = ChangeDetectionOptionsFromProto(p);
    ASSERT_FALSE(o.ok()) << name;
    EXPECT_EQ(o.status().code(), StatusCode::kInvalidArgument);
    EXPECT_NE(o.status().message().find("options." + name), std::string::npos)
        << o.status().message();
  };
  v1::ChangeDetectionOptions p;
  p.set_agreement_tau(0.F);
  expect_named(p, "agreement_tau");
  p = {};
  p.set_in_place_min_agreement(std::numeric_limits<float>::quiet_NaN());
  expect_named(p, "in_place_min_agreement");
  p = {};
  p.set_moved_min_agreement(2.F);
  expect_named(p, "moved_min_agreement");
  p = {};
  p.set_max_motion(-1.F);
  expect_named(p, "max_motion");
  p = {};
  p.set_refine_rounds(9);
  expect_named(p, "refine_rounds");
  p = {};
  p.mutable_registration()->mutable_align()->set_top_k(0);
  auto bad_k = ChangeDetectionOptionsFromProto(p);
  ASSERT_FALSE(bad_k.ok());
  EXPECT_EQ(bad_k.status().code(), StatusCode::kInvalidArgument);
}

TEST(ChangesCodecTest, AResultKeepsEveryObjectsClassIdsAndMotion) {
  ChangeDetectionResult r;
  r.registered = true;
  r.registration.success = true;
  r.transform(0, 3) = 1.5F;
  ObjectChange moved;
  moved.change = ChangeClass::kMoved;
  moved.reference_id = 4;
  moved.rescan_id = 4;
  moved.reference_label = "sofa";
  moved.rescan_label = "sofa";
  moved.motion(1, 3) = 0.8F;
  moved.motion_translation = 0.8F;
  moved.motion_rotation_deg = 12.F;
  ObjectChange removed;
  removed.change = ChangeClass::kRemoved;
  removed.reference_id = 6;
  removed.reference_label = "box";
  ObjectChange added;
  added.change = ChangeClass::kAdded;
  added.rescan_id = 9;
  added.rescan_label = "bag";
  r.objects = {moved, removed, added};
  r.counts.moved = 1;
  r.counts.removed = 1;
  r.counts.added = 1;

  v1::ChangesResult p;
  ChangesResultToProto(r, &p);
  ASSERT_EQ(p.objects_size(), 3);
  EXPECT_EQ(p.objects(0).change(), v1::CHANGE_CLASS_MOVED);
  EXPECT_EQ(p.objects(0).reference_id(), 4);
  auto motion = TransformFromProto(p.objects(0).motion());
  ASSERT_TRUE(motion.ok());
  EXPECT_FLOAT_EQ((*motion)(1, 3), 0.8F);
  EXPECT_FLOAT_EQ(p.objects(0).motion_rotation_deg(), 12.F);
  EXPECT_EQ(p.objects(1).change(), v1::CHANGE_CLASS_REMOVED);
  EXPECT_FALSE(p.objects(1).has_rescan_id());
  EXPECT_FALSE(p.objects(1).has_motion());
  EXPECT_EQ(p.objects(2).change(), v1::CHANGE_CLASS_ADDED);
  EXPECT_FALSE(p.objects(2).has_reference_id());
  EXPECT_EQ(p.objects(2).rescan_id(), 9);
  EXPECT_EQ(p.counts().moved(), 1);
  EXPECT_EQ(p.counts().unchanged(), 0);
  auto transform = TransformFromProto(p.transform());
  ASSERT_TRUE(transform.ok());
  EXPECT_FLOAT_EQ((*transform)(0, 3), 1.5F);
}

TEST(ChangesCodecTest, AChangesSpecIsItsOwnKindWithTheReferenceFirst) {
  v1::JobSpec spec;
  spec.mutable_changes()->mutable_reference()->set_scene_ref("sha256:ref");
  spec.mutable_changes()->mutable_rescan()->set_scene_ref("sha256:rescan");
  auto kind = KindOfSpec(spec);
  ASSERT_TRUE(kind.ok());
  EXPECT_EQ(*kind, JobKind::kChanges);
  EXPECT_EQ(JobKindName(JobKind::kChanges), "changes");
  EXPECT_EQ(JobKindFromName("changes"), JobKind::kChanges);
  EXPECT_TRUE(IsValidJobKind(6));
  EXPECT_EQ(JobKindToProto(JobKind::kChanges), v1::JOB_KIND_CHANGES);
  EXPECT_EQ(SceneRefsOfSpec(spec), (std::vector<std::string>{"sha256:ref", "sha256:rescan"}));
}

}  // namespace
}  // namespace sgalign::service
