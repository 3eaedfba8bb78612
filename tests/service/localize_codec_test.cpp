// The localize job's codec (job_codec.h): options with their defaults and range checks, the
// mosaic job a map is built from, and the result message.
#include <gtest/gtest.h>

#include "service/api/job_codec.h"

namespace sgalign::service {
namespace {

TEST(LocalizeCodecTest, UnsetOptionsAreTheDefaults) {
  auto o = LocalizeOptionsFromProto(v1::LocalizeOptions());
  ASSERT_TRUE(o.ok()) << o.status().ToString();
  EXPECT_EQ(o->localize.top_k, 0);  // the registration's K
  EXPECT_TRUE(o->localize.refinement.enabled);
  EXPECT_FLOAT_EQ(o->map.fuse_distance, MosaicMapConfig{}.fuse_distance);
  EXPECT_EQ(o->localize.registration.align.top_k, RegisterOptions{}.align.top_k);
}

TEST(LocalizeCodecTest, OptionsAreTakenAndOutOfRangeOnesNamed) {
  v1::LocalizeOptions p;
  p.set_top_k(7);
  p.set_refine_on_map(false);
  p.set_fuse_distance(0.5F);
  p.mutable_registration()->set_inlier_threshold(0.05F);
  auto o = LocalizeOptionsFromProto(p);
  ASSERT_TRUE(o.ok());
  EXPECT_EQ(o->localize.top_k, 7);
  EXPECT_FALSE(o->localize.refinement.enabled);
  EXPECT_FLOAT_EQ(o->map.fuse_distance, 0.5F);
  EXPECT_FLOAT_EQ(o->localize.registration.inlier_threshold, 0.05F);

  const auto bad = [](const v1::LocalizeOptions& proto, const std::string& field) {
    auto r = LocalizeOptionsFromProto(proto);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument);
    EXPECT_NE(r.status().message().find(field), std::string::npos) << r.status().message();
  };
  v1::LocalizeOptions q;
  q.set_top_k(51);
  bad(q, "top_k");
  q.set_top_k(0);
  bad(q, "top_k");
  q = {};
  q.set_fuse_distance(0.F);
  bad(q, "fuse_distance");
  q.set_fuse_distance(std::numeric_limits<float>::quiet_NaN());
  bad(q, "fuse_distance");
  q = {};
  q.mutable_registration()->mutable_align()->set_top_k(0);
  bad(q, "top_k");
}

// A finished mosaic of two scenes, scene 1 placed, scene 0 not.
JobRecord MosaicRecord() {
  JobRecord r;
  r.job_id = "job-1";
  r.kind = JobKind::kMosaic;
  r.state = JobState::kSucceeded;
  v1::JobSpec spec;
  spec.mutable_mosaic()->add_scenes()->set_scene_ref("sha256:a");
  spec.mutable_mosaic()->add_scenes()->set_scene_ref("sha256:b");
  spec.SerializeToString(&r.request);
  v1::JobResult result;
  v1::MosaicResult* m = result.mutable_mosaic();
  v1::ScenePose* p0 = m->add_poses();
  p0->set_scene_index(0);
  p0->set_placed(false);
  v1::ScenePose* p1 = m->add_poses();
  p1->set_scene_index(1);
  p1->set_placed(true);
  Eigen::Matrix4f pose = Eigen::Matrix4f::Identity();
  pose(0, 3) = 2.F;
  TransformToProto(pose, p1->mutable_pose());
  v1::MosaicEdge* e = m->add_edges();
  e->set_src_index(0);
  e->set_ref_index(1);
  e->mutable_registration()->set_success(true);
  TransformToProto(Eigen::Matrix4f::Identity(), e->mutable_registration()->mutable_transform());
  v1::NodeMatch* nm = e->mutable_registration()->add_matches_used();
  nm->set_src_id(3);
  nm->add_candidates()->set_ref_id(4);
  result.SerializeToString(&r.result);
  return r;
}

TEST(LocalizeCodecTest, AMosaicJobGivesItsScenesPosesAndEdges) {
  auto s = MosaicMapSourceOf(MosaicRecord());
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  ASSERT_EQ(s->scene_refs, (std::vector<std::string>{"sha256:a", "sha256:b"}));
  ASSERT_EQ(s->poses.size(), 2U);
  EXPECT_FALSE(s->poses[0].has_value());
  ASSERT_TRUE(s->poses[1].has_value());
  EXPECT_FLOAT_EQ((*s->poses[1])(0, 3), 2.F);
  ASSERT_EQ(s->edges.size(), 1U);
  EXPECT_TRUE(s->edges[0].registration.success);
  ASSERT_EQ(s->edges[0].registration.matches_used.size(), 1U);
  EXPECT_EQ(s->edges[0].registration.matches_used[0].candidates[0].ref_id, 4);
}

TEST(LocalizeCodecTest, OnlyASucceededMosaicIsAMap) {
  JobRecord align = MosaicRecord();
  align.kind = JobKind::kAlign;
  EXPECT_EQ(MosaicMapSourceOf(align).status().code(), StatusCode::kInvalidArgument);
  JobRecord running = MosaicRecord();
  running.state = JobState::kRunning;
  auto r = MosaicMapSourceOf(running);
  EXPECT_EQ(r.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(r.status().message().find("running"), std::string::npos) << r.status().message();
  JobRecord corrupt = MosaicRecord();
  corrupt.result = "not a proto \xff\xff";
  EXPECT_EQ(MosaicMapSourceOf(corrupt).status().code(), StatusCode::kDataLoss);
  JobRecord out_of_range = MosaicRecord();
  v1::JobResult result;
  ASSERT_TRUE(result.ParseFromString(out_of_range.result));
  result.mutable_mosaic()->mutable_poses(1)->set_scene_index(9);
  result.SerializeToString(&out_of_range.result);
  EXPECT_EQ(MosaicMapSourceOf(out_of_range).status().code(), StatusCode::kDataLoss);
}

TEST(LocalizeCodecTest, ResultCarriesThePoseScoresAndTheMapObjectsSources) {
  LocalizationResult r;
  r.localized = true;
  r.pose(1, 3) = 0.5F;
  r.scan_objects = 4;
  r.map_objects = 2;
  r.scan_coverage = 0.75F;
  r.map_refined = true;
  r.map_fitness = 0.97F;
  r.alignment.assignment.push_back({3, 1, 0.9F, true});
  MosaicMap map;
  map.map.objects.resize(2);
  map.map.objects[0].id = 1;
  map.map.objects[1].id = 2;
  map.sources = {{{0, 3}, {1, 4}}, {{1, 7}}};
  map.fused_objects = 1;
  v1::LocalizeResult out;
  LocalizeResultToProto(r, &map, {"sha256:a", "sha256:b"}, &out);
  EXPECT_TRUE(out.localized());
  ASSERT_EQ(out.pose().m_size(), 16);
  EXPECT_FLOAT_EQ(out.pose().m(7), 0.5F);
  EXPECT_FLOAT_EQ(out.scan_coverage(), 0.75F);
  EXPECT_TRUE(out.map_refined());
  EXPECT_FLOAT_EQ(out.map_fitness(), 0.97F);
  EXPECT_EQ(out.alignment().assignment_size(), 1);
  EXPECT_EQ(out.fused_objects(), 1);
  ASSERT_EQ(out.map_objects_sources_size(), 2);
  ASSERT_EQ(out.map_objects_sources(0).sources_size(), 2);
  EXPECT_EQ(out.map_objects_sources(0).sources(1).scene_ref(), "sha256:b");
  EXPECT_EQ(out.map_objects_sources(0).sources(1).object_id(), 4);
  v1::LocalizeResult scene_map;
  LocalizeResultToProto(r, nullptr, {}, &scene_map);
  EXPECT_EQ(scene_map.map_objects_sources_size(), 0);
}

TEST(LocalizeCodecTest, LocalizeSpecsHaveTheirKindAndScenes) {
  v1::JobSpec spec;
  spec.mutable_localize()->mutable_scan()->set_scene_ref("sha256:s");
  spec.mutable_localize()->mutable_map()->mutable_scene()->set_scene_ref("sha256:m");
  auto kind = KindOfSpec(spec);
  ASSERT_TRUE(kind.ok());
  EXPECT_EQ(*kind, JobKind::kLocalize);
  EXPECT_EQ(JobKindName(JobKind::kLocalize), "localize");
  EXPECT_EQ(JobKindFromName("localize"), JobKind::kLocalize);
  EXPECT_TRUE(IsValidJobKind(5));
  EXPECT_EQ(SceneRefsOfSpec(spec), (std::vector<std::string>{"sha256:s", "sha256:m"}));
  spec.mutable_localize()->mutable_map()->set_mosaic_job_id("job-1");
  EXPECT_EQ(SceneRefsOfSpec(spec), (std::vector<std::string>{"sha256:s"}));
}

}  // namespace
}  // namespace sgalign::service
