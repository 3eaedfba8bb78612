// MosaicOptions between sgalign.v1 and the pipeline: the method's default, the global mosaic's
// screening and pose-graph options with their ranges, and the global result's fields.
#include <gtest/gtest.h>

#include "service/api/job_codec.h"

namespace sgalign::service {
namespace {

TEST(MosaicOptionsCodec, UnsetMethodIsGlobalWithTheDefaults) {
  auto o = MosaicOptionsFromProto(v1::MosaicOptions(), 3);
  ASSERT_TRUE(o.ok()) << o.status().ToString();
  EXPECT_EQ(o->method, MosaicMethod::kGlobal);
  EXPECT_EQ(o->screening.top_k, PairScreeningConfig().top_k);
  EXPECT_FLOAT_EQ(o->screening.min_score, PairScreeningConfig().min_score);
  EXPECT_EQ(o->pose_graph.model, PoseGraphModel::kYawTranslation);
  EXPECT_EQ(o->pose_graph.min_consistent_pairs, PoseGraphConfig().min_consistent_pairs);
}

TEST(MosaicOptionsCodec, ExplicitOptionsReachThePipeline) {
  v1::MosaicOptions p;
  p.set_method(v1::MOSAIC_METHOD_TO_ORIGIN);
  p.mutable_screening()->set_top_k(7);
  p.mutable_screening()->set_min_score(0.6F);
  p.mutable_pose_graph()->set_model(v1::POSE_GRAPH_MODEL_RIGID);
  p.mutable_pose_graph()->set_max_translation_residual(0.1F);
  p.mutable_pose_graph()->set_max_rotation_residual_deg(3.F);
  p.mutable_pose_graph()->set_min_consistent_pairs(0);
  auto o = MosaicOptionsFromProto(p, 3);
  ASSERT_TRUE(o.ok()) << o.status().ToString();
  EXPECT_EQ(o->method, MosaicMethod::kToOrigin);
  EXPECT_EQ(o->screening.top_k, 7);
  EXPECT_FLOAT_EQ(o->screening.min_score, 0.6F);
  EXPECT_EQ(o->pose_graph.model, PoseGraphModel::kRigid);
  EXPECT_FLOAT_EQ(o->pose_graph.max_translation_residual, 0.1F);
  EXPECT_FLOAT_EQ(o->pose_graph.max_rotation_residual_deg, 3.F);
  EXPECT_EQ(o->pose_graph.min_consistent_pairs, 0);
}

TEST(MosaicOptionsCodec, OutOfRangeOptionsAreInvalidArgumentNamingTheField) {
  const auto refused = [](const v1::MosaicOptions& p, const char* field) {
    auto o = MosaicOptionsFromProto(p, 3);
    ASSERT_EQ(o.status().code(), StatusCode::kInvalidArgument) << field;
    EXPECT_NE(o.status().message().find(field), std::string::npos) << o.status().message();
  };
  v1::MosaicOptions p;
  p.mutable_screening()->set_top_k(-1);
  refused(p, "screening.top_k");
  p = {};
  p.mutable_screening()->set_min_score(-0.5F);
  refused(p, "screening.min_score");
  p = {};
  p.mutable_pose_graph()->set_max_translation_residual(0.F);
  refused(p, "max_translation_residual");
  p = {};
  p.mutable_pose_graph()->set_max_rotation_residual_deg(200.F);
  refused(p, "max_rotation_residual_deg");
  p = {};
  p.mutable_pose_graph()->set_min_consistent_pairs(-1);
  refused(p, "min_consistent_pairs");
  p = {};
  p.mutable_pose_graph()->set_min_consistent_pairs(1001);
  refused(p, "min_consistent_pairs");
  p = {};
  p.set_method(static_cast<v1::MosaicMethod>(9));
  refused(p, "method");
}

TEST(MosaicOptionsCodec, GlobalResultCarriesComponentsResidualsAndRejectedEdges) {
  MosaicResult r;
  r.poses = {Eigen::Matrix4f::Identity(), std::nullopt};
  r.unplaced = {1};
  r.component = {0, 1};
  r.component_poses = {Eigen::Matrix4f::Identity(), Eigen::Matrix4f::Identity()};
  MosaicEdge rejected;
  rejected.src_index = 1;
  rejected.ref_index = 0;
  rejected.screening_score = 0.9F;
  rejected.residual = {true, 1.5F, 40.F};
  r.rejected_edges.push_back(rejected);
  MosaicEdge weak = rejected;
  weak.weak_evidence = true;
  weak.residual = {};
  r.rejected_edges.push_back(weak);
  v1::MosaicResult out;
  MosaicResultToProto(r, {"a", "b"}, &out);
  ASSERT_EQ(out.poses_size(), 2);
  EXPECT_EQ(out.poses(1).component(), 1);
  EXPECT_FALSE(out.poses(1).placed());
  EXPECT_EQ(out.poses(1).component_pose().m_size(), 16);
  ASSERT_EQ(out.rejected_edges_size(), 2);
  EXPECT_FALSE(out.rejected_edges(0).weak_evidence());
  EXPECT_TRUE(out.rejected_edges(1).weak_evidence());
  EXPECT_FALSE(out.rejected_edges(1).residual().evaluated());
  EXPECT_FLOAT_EQ(out.rejected_edges(0).screening_score(), 0.9F);
  EXPECT_TRUE(out.rejected_edges(0).residual().evaluated());
  EXPECT_FLOAT_EQ(out.rejected_edges(0).residual().translation_m(), 1.5F);
  EXPECT_FLOAT_EQ(out.rejected_edges(0).residual().rotation_deg(), 40.F);
}

}  // namespace
}  // namespace sgalign::service
