#include "sgalign/core/validation.h"

#include <limits>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

namespace sgalign {
namespace {

SceneGraph TwoChairs() {
  SceneGraph g;
  g.scene_id = "scan-a";
  for (int id : {1, 2}) {
    SceneObject o;
    o.id = id;
    o.label = "chair";
    o.points.xyz = {{0.F, 0.F, 0.F}, {0.1F, 0.2F, 0.3F}};
    g.objects.push_back(o);
  }
  g.relationships.push_back({1, 2, 2});  // 1 left 2
  return g;
}

void ExpectInvalid(const SceneGraph& g, const std::string& needle,
                   StatusCode code = StatusCode::kInvalidArgument,
                   const ValidationLimits& limits = {}) {
  Status s = ValidateSceneGraph(g, limits);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.code(), code) << s.ToString();
  EXPECT_NE(s.message().find(needle), std::string::npos) << s.ToString();
  EXPECT_NE(s.message().find("scan-a"), std::string::npos) << "message names the scene";
}

TEST(ValidationTest, AcceptsAWellFormedGraph) { EXPECT_TRUE(ValidateSceneGraph(TwoChairs()).ok()); }

TEST(ValidationTest, RejectsDuplicateObjectIds) {
  SceneGraph g = TwoChairs();
  g.objects[1].id = 1;
  ExpectInvalid(g, "duplicate object id 1");
}

TEST(ValidationTest, RejectsRelationshipsNamingUnknownObjects) {
  SceneGraph g = TwoChairs();
  g.relationships.push_back({1, 99, 3});
  ExpectInvalid(g, "object 99 is not an object");
  g.relationships.back() = {42, 1, 3};
  ExpectInvalid(g, "subject 42");
}

TEST(ValidationTest, RejectsUnknownPredicates) {
  SceneGraph g = TwoChairs();
  g.relationships[0].predicate = 41;
  ExpectInvalid(g, "unknown predicate index 41");
}

TEST(ValidationTest, RejectsNonFiniteCoordinates) {
  SceneGraph g = TwoChairs();
  g.objects[0].points.xyz[1].y() = std::numeric_limits<float>::quiet_NaN();
  ExpectInvalid(g, "object 1: point 1 has a non-finite coordinate");
  g = TwoChairs();
  g.objects[1].points.xyz[0].z() = std::numeric_limits<float>::infinity();
  ExpectInvalid(g, "object 2: point 0");
}

TEST(ValidationTest, AcceptsObjectsWithoutPointsUnlessPointsAreRequired) {
  SceneGraph g = TwoChairs();
  g.objects[0].points.xyz.clear();
  EXPECT_TRUE(ValidateSceneGraph(g).ok());
  ValidationLimits strict;
  strict.require_points = true;
  ExpectInvalid(g, "has no points", StatusCode::kInvalidArgument, strict);
}

TEST(ValidationTest, AGraphOnlyObjectsCentroidAndBoxMustBeFiniteAndTheBoxARotation) {
  SceneGraph g = TwoChairs();
  for (SceneObject& o : g.objects) o.points = {};
  g.objects[0].centroid = Eigen::Vector3f(1.F, 2.F, 0.5F);
  ObjectBox box;
  box.centre = Eigen::Vector3f(1.F, 2.F, 0.5F);
  box.size = Eigen::Vector3f(0.5F, 0.5F, 1.F);
  box.rotation = Eigen::AngleAxisf(0.3F, Eigen::Vector3f::UnitZ()).toRotationMatrix();
  g.objects[1].box = box;
  EXPECT_TRUE(g.IsGraphOnly());
  EXPECT_TRUE(ValidateSceneGraph(g).ok());
  EXPECT_EQ(*ObjectPosition(g.objects[1]), box.centre);
  g.objects[0].centroid->x() = std::numeric_limits<float>::quiet_NaN();
  ExpectInvalid(g, "object 1: centroid is not finite");
  g.objects[0].centroid.reset();
  EXPECT_FALSE(ObjectPosition(g.objects[0]).has_value());
  g.objects[1].box->size.z() = -1.F;
  ExpectInvalid(g, "object 2: box size must be finite and >= 0");
  g.objects[1].box->size.z() = 1.F;
  g.objects[1].box->rotation(0, 0) = 2.F;
  ExpectInvalid(g, "object 2: box rotation is not a rotation");
}

TEST(ValidationTest, RejectsEmptyScenes) {
  SceneGraph g = TwoChairs();
  g.objects.clear();
  g.relationships.clear();
  ExpectInvalid(g, "no objects");
}

TEST(ValidationTest, RejectsAbsurdSizesWithResourceExhausted) {
  SceneGraph g = TwoChairs();
  ValidationLimits small;
  small.max_objects = 1;
  ExpectInvalid(g, "2 objects exceed the limit of 1", StatusCode::kResourceExhausted, small);
  small = {};
  small.max_points_per_object = 1;
  ExpectInvalid(g, "per-object limit", StatusCode::kResourceExhausted, small);
  g = TwoChairs();
  g.objects[0].points.xyz[0].x() = 3.0e7F;
  ExpectInvalid(g, "exceeds");
}

TEST(ValidationTest, RejectsColourCountMismatch) {
  SceneGraph g = TwoChairs();
  g.objects[0].points.rgb = {{1, 2, 3}};
  ExpectInvalid(g, "1 colours for 2 points");
}

TEST(ValidationTest, ValidationDoesNotModifyTheGraph) {
  SceneGraph g = TwoChairs();
  g.relationships.push_back({1, 77, 3});
  const std::size_t before = g.relationships.size();
  EXPECT_FALSE(ValidateSceneGraph(g).ok());
  EXPECT_EQ(g.relationships.size(), before);
  EXPECT_EQ(g.objects.size(), 2U);
}

}  // namespace
}  // namespace sgalign
