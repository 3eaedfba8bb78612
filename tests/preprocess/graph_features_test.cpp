// The graph-only pre-processing: objects placed by their positions, every object kept, one
// "sample" each; boxes give the floor and the radii; a graph without positions has no geometry.
#include "sgalign/preprocess/graph_features.h"

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "sgalign/preprocess/invariant_frame.h"

namespace sgalign {
namespace {

AttributeVocabulary Vocabulary() {
  auto vocab = AttributeVocabulary::FromTerms({{"color", "white"}, {"color", "brown"}});
  EXPECT_TRUE(vocab.ok());
  return std::move(*vocab);
}

FeatureOptions GraphOptions() {
  FeatureOptions o;
  o.graph_only = true;
  o.frame = FeatureFrame::kInvariant;
  return o;
}

SceneObject Object(std::int32_t id, const char* label) {
  SceneObject o;
  o.id = id;
  o.label = label;
  return o;
}

TEST(GraphFeatures, ObjectsWithPointsArePlacedAtTheirMeanAndNoneIsDropped) {
  SceneGraph g;
  g.scene_id = "s";
  g.objects.push_back(Object(1, "floor"));
  g.objects[0].points.xyz = {{0.F, 0.F, 0.F}, {2.F, 0.F, 0.F}, {2.F, 2.F, 0.F}, {0.F, 2.F, 0.F}};
  g.objects.push_back(Object(2, "lamp"));  // three points: below any point minimum
  g.objects[1].points.xyz = {{1.F, 1.F, 1.F}, {1.F, 1.F, 1.5F}, {1.F, 1.F, 2.F}};
  g.objects[1].attributes["color"] = {"white"};
  g.relationships.push_back({2, 1, 1});
  FeatureReport report;
  auto f = BuildSceneFeatures(g, Vocabulary(), GraphOptions(), &report);
  ASSERT_TRUE(f.ok()) << f.status().ToString();
  EXPECT_EQ(f->object_ids, (std::vector<std::int32_t>{1, 2}));
  EXPECT_TRUE(report.dropped_object_ids.empty());
  EXPECT_EQ(f->num_points, 1);
  ASSERT_EQ(f->object_centres.rows(), 2);
  EXPECT_TRUE(f->object_centres.row(0).isApprox(Eigen::RowVector3f(1.F, 1.F, 0.F)));
  EXPECT_TRUE(f->object_centres.row(1).isApprox(Eigen::RowVector3f(1.F, 1.F, 1.5F)));
  EXPECT_TRUE(f->points.isApprox(f->object_centres));
  ASSERT_EQ(f->object_radii.size(), 2U);
  EXPECT_NEAR(f->object_radii[0], std::sqrt(2.F), 1e-5F);
  EXPECT_NEAR(f->object_radii[1], 0.5F, 1e-5F);
  // The invariant structure rows of the positions, the floor at the lowest point.
  const std::vector<Eigen::Vector3f> centres = {{1.F, 1.F, 0.F}, {1.F, 1.F, 1.5F}};
  const std::vector<RowRelationship> rels = {{1, 0, 1}};
  EXPECT_TRUE(f->structure.isApprox(InvariantStructureFeatures(centres, rels, 0.F)));
  EXPECT_EQ(f->attributes(1, 0), 1.F);
  EXPECT_EQ(f->relationships(1, 1), 1.F);
}

TEST(GraphFeatures, BoxesGiveTheFloorAndTheRadiusAndACentroidWinsOverTheBoxCentre) {
  SceneGraph g;
  g.scene_id = "s";
  g.objects.push_back(Object(1, "table"));
  ObjectBox box;
  box.centre = {0.F, 0.F, 0.5F};
  box.size = {2.F, 1.F, 1.F};
  // Tipped 90 degrees about x: its 1 m y extent now spans z, its 1 m z extent spans y.
  box.rotation = Eigen::AngleAxisf(0.5F * static_cast<float>(M_PI), Eigen::Vector3f::UnitX())
                     .toRotationMatrix();
  g.objects[0].box = box;
  g.objects.push_back(Object(2, "chair"));
  g.objects[1].centroid = Eigen::Vector3f(3.F, 0.F, 1.2F);
  ObjectBox chair_box;
  chair_box.centre = {9.F, 9.F, 9.F};
  g.objects[1].box = chair_box;
  auto f = BuildSceneFeatures(g, Vocabulary(), GraphOptions());
  ASSERT_TRUE(f.ok()) << f.status().ToString();
  EXPECT_TRUE(f->object_centres.row(1).isApprox(Eigen::RowVector3f(3.F, 0.F, 1.2F)));
  EXPECT_NEAR(f->object_radii[0], 0.5F * std::sqrt(6.F), 1e-5F);
  // Floor = the table's lowest corner, z = 0: the chair's height above it is 1.2.
  EXPECT_NEAR(f->structure(0, 0), 0.5F, 1e-5F);
  EXPECT_NEAR(f->structure(1, 0), 1.2F, 1e-5F);
}

TEST(GraphFeatures, AGraphWithoutPositionsHasNoGeometry) {
  SceneGraph g;
  g.scene_id = "s";
  g.objects.push_back(Object(1, "floor"));
  g.objects.push_back(Object(2, "chair"));
  g.objects[1].centroid = Eigen::Vector3f(1.F, 0.F, 0.F);  // one placed object is not enough
  g.relationships.push_back({2, 1, 1});
  auto f = BuildSceneFeatures(g, Vocabulary(), GraphOptions());
  ASSERT_TRUE(f.ok()) << f.status().ToString();
  EXPECT_EQ(f->num_objects(), 2);
  EXPECT_EQ(f->object_centres.rows(), 0);
  EXPECT_TRUE(f->object_radii.empty());
  EXPECT_TRUE(f->structure.isZero());
  EXPECT_EQ(f->relationships(1, 1), 1.F);
}

TEST(GraphFeatures, TooFewObjectsAndDuplicateIdsAreRefused) {
  SceneGraph g;
  g.scene_id = "s";
  g.objects.push_back(Object(1, "floor"));
  EXPECT_EQ(BuildSceneFeatures(g, Vocabulary(), GraphOptions()).status().code(),
            StatusCode::kFailedPrecondition);
  g.objects.push_back(Object(1, "chair"));
  EXPECT_EQ(BuildSceneFeatures(g, Vocabulary(), GraphOptions()).status().code(),
            StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace sgalign
