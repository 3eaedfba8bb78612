#include "sgalign/io/scene_json.h"

#include <cmath>
#include <limits>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/io/io_test_util.h"

namespace sgalign {
namespace {

using ::sgalign::testing::ExpectScenesEqual;
using ::sgalign::testing::SampleScenes;
using ::sgalign::testing::TempDir;
using ::testing::HasSubstr;

// A valid single-scene document; tests replace parts of it.
constexpr std::string_view kOneScene = R"({
  "scene_id": "room",
  "objects": [
    {"id": 1, "label": "floor", "xyz": [0, 0, 0, 1, 0, 0]},
    {"id": 2, "label": "chair", "attributes": {"color": ["red"]}, "xyz": [0.5, 0.5, 0.5],
     "rgb": [255, 0, 0]}
  ],
  "relationships": [[2, 1, "standing on"], [2, 1, 6]]
})";

Status ParseError(std::string_view text, const ValidationLimits& limits = {}) {
  return ParseSceneGraphJson(text, limits).status();
}

TEST(SceneGraphJson, FileRoundTripKeepsEveryField) {
  TempDir dir;
  const std::vector<SceneGraph> scenes = SampleScenes();
  ASSERT_TRUE(WriteSceneGraphJson(dir / "scenes.json", scenes).ok());
  auto read = ReadSceneGraphJson(dir / "scenes.json");
  ASSERT_TRUE(read.ok()) << read.status().ToString();
  ASSERT_EQ(read->size(), 2U);
  ExpectScenesEqual(scenes[0], (*read)[0]);
  ExpectScenesEqual(scenes[1], (*read)[1]);
}

TEST(SceneGraphJson, WritingTheSameScenesTwiceGivesTheSameBytes) {
  EXPECT_EQ(SceneGraphsToJson(SampleScenes()), SceneGraphsToJson(SampleScenes()));
}

TEST(SceneGraphJson, WritesTheCollectionFormWithPredicateNames) {
  const std::string text = SceneGraphsToJson(SampleScenes());
  EXPECT_THAT(text, HasSubstr("\"format\": \"sgalign-scene-graph\""));
  EXPECT_THAT(text, HasSubstr("\"version\": 1"));
  EXPECT_THAT(text, HasSubstr("[4, 1, \"standing on\"]"));
}

TEST(SceneGraphJson, ReadsASingleSceneObjectWithPredicatesByNameOrIndex) {
  auto scenes = ParseSceneGraphJson(kOneScene);
  ASSERT_TRUE(scenes.ok()) << scenes.status().ToString();
  ASSERT_EQ(scenes->size(), 1U);
  const SceneGraph& g = (*scenes)[0];
  EXPECT_EQ(g.scene_id, "room");
  ASSERT_EQ(g.objects.size(), 2U);
  EXPECT_EQ(g.objects[0].points.size(), 2U);
  EXPECT_FALSE(g.objects[0].points.has_color());
  EXPECT_EQ(g.objects[1].points.rgb[0], (Rgb{255, 0, 0}));
  EXPECT_EQ(g.objects[1].attributes.at("color"), std::vector<std::string>{"red"});
  EXPECT_EQ(g.relationships, (std::vector<Relationship>{{2, 1, 15}, {2, 1, 6}}));
}

TEST(SceneGraphJson, CoordinatesSurviveTheRoundTripBitForBit) {
  SceneGraph g;
  g.scene_id = "precision";
  SceneObject o;
  o.id = 1;
  o.label = "thing";
  o.points.xyz = {{0.1F, -1.0e-7F, 12345.678F}, {std::nextafter(1.0F, 2.0F), 3.4e-38F, -99999.99F}};
  g.objects = {o};
  auto back = ParseSceneGraphJson(SceneGraphsToJson({g}));
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ((*back)[0].objects[0].points.xyz, o.points.xyz);
}

TEST(SceneGraphJson, RejectsAnUnknownPredicateName) {
  Status s = ParseError(R"({"objects": [{"id": 1, "label": "a", "xyz": [0,0,0]},
                                       {"id": 2, "label": "b", "xyz": [1,1,1]}],
                           "relationships": [[1, 2, "floating above"]]})");
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("relationships[0]: unknown predicate \"floating above\""));
}

TEST(SceneGraphJson, RejectsAPredicateIndexOutsideTheVocabulary) {
  Status s = ParseError(R"({"objects": [{"id": 1, "label": "a", "xyz": [0,0,0]}],
                           "relationships": [[1, 1, 41]]})");
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("predicate index 41 is outside 0..40"));
}

TEST(SceneGraphJson, RejectsARelationshipToAnUnknownObject) {
  Status s = ParseError(R"({"scene_id": "s", "objects": [{"id": 1, "label": "a", "xyz": [0,0,0]}],
                           "relationships": [[1, 99, 3]]})");
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("scene s: relationship 0: object 99 is not an object"));
}

TEST(SceneGraphJson, RejectsDuplicateObjectIds) {
  Status s = ParseError(R"({"objects": [{"id": 7, "label": "a", "xyz": [0,0,0]},
                                       {"id": 7, "label": "b", "xyz": [1,1,1]}]})");
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("duplicate object id 7"));
}

TEST(SceneGraphJson, RejectsDuplicateSceneIds) {
  Status s = ParseError(R"({"format": "sgalign-scene-graph", "version": 1, "scenes": [
      {"scene_id": "x", "objects": [{"id": 1, "label": "a", "xyz": [0,0,0]}]},
      {"scene_id": "x", "objects": [{"id": 1, "label": "a", "xyz": [0,0,0]}]}]})");
  EXPECT_THAT(s.message(), HasSubstr("duplicate scene id \"x\""));
}

TEST(SceneGraphJson, RejectsNonFiniteCoordinates) {
  // JSON has no NaN; an overflowing literal is the closest a file can get.
  Status s = ParseError(R"({"objects": [{"id": 1, "label": "a", "xyz": [0, 1e999, 0]}]})");
  EXPECT_FALSE(s.ok());
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
}

TEST(SceneGraphJson, WriterRefusesNaNAndLeavesNoFile) {
  TempDir dir;
  std::vector<SceneGraph> scenes = SampleScenes();
  scenes[1].objects[0].points.xyz[2].y() = std::numeric_limits<float>::quiet_NaN();
  Status s = WriteSceneGraphJson(dir / "bad.json", scenes);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("object 2 has a non-finite coordinate"));
  EXPECT_FALSE(std::filesystem::exists(dir / "bad.json"));
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
}

TEST(SceneGraphJson, RejectsUnknownKeysSoTyposDoNotDropData) {
  Status s = ParseError(R"({"objects": [{"id": 1, "label": "a", "xyz": [0,0,0]}],
                           "relationship": [[1, 1, 0]]})");
  EXPECT_THAT(s.message(), HasSubstr("unknown key \"relationship\""));
}

TEST(SceneGraphJson, RejectsAnotherFormatVersion) {
  Status s = ParseError(R"({"format": "sgalign-scene-graph", "version": 2, "scenes": []})");
  EXPECT_EQ(s.code(), StatusCode::kUnimplemented);
}

TEST(SceneGraphJson, RejectsAnXyzArrayThatIsNotWholePoints) {
  Status s = ParseError(R"({"objects": [{"id": 3, "label": "a", "xyz": [0, 0, 0, 1]}]})");
  EXPECT_THAT(s.message(), HasSubstr("4 numbers is not a whole number of points"));
}

TEST(SceneGraphJson, RejectsColoursThatDoNotMatchThePoints) {
  Status s =
      ParseError(R"({"objects": [{"id": 3, "label": "a", "xyz": [0, 0, 0], "rgb": [1, 2]}]})");
  EXPECT_THAT(s.message(), HasSubstr("object 3: rgb: 2 values for 1 points"));
  s = ParseError(R"({"objects": [{"id": 3, "label": "a", "xyz": [0, 0, 0], "rgb": [1, 2, 300]}]})");
  EXPECT_THAT(s.message(), HasSubstr("not an integer in 0..255"));
}

TEST(SceneGraphJson, RejectsTruncatedText) {
  Status s = ParseError(kOneScene.substr(0, kOneScene.size() / 2));
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("JSON syntax error"));
}

TEST(SceneGraphJson, RejectsHostileNestingWithoutCrashing) {
  const std::string deep = std::string(100000, '[') + std::string(100000, ']');
  Status s = ParseError(deep);
  EXPECT_THAT(s.message(), HasSubstr("nested deeper than"));
}

TEST(SceneGraphJson, EveryTruncationIsAnErrorNotACrash) {
  const std::string text = SceneGraphsToJson(SampleScenes());
  for (std::size_t n = 0; n + 2 < text.size(); n += 7) {
    EXPECT_FALSE(ParseSceneGraphJson(text.substr(0, n)).ok()) << "prefix of " << n << " bytes";
  }
}

TEST(SceneGraphJson, RejectsWrongTypesWithTheFieldName) {
  Status s = ParseError(R"({"objects": [{"id": "one", "label": "a"}]})");
  EXPECT_THAT(s.message(), HasSubstr("id: expected an integer, found string"));
  s = ParseError(R"({"objects": [{"id": 1.5, "label": "a"}]})");
  EXPECT_THAT(s.message(), HasSubstr("fractional"));
  s = ParseError(R"({"objects": [{"id": 4294967296, "label": "a"}]})");
  EXPECT_THAT(s.message(), HasSubstr("does not fit a 32-bit integer"));
}

TEST(SceneGraphJson, ObjectsWithoutPointsAreRefusedOnlyWhenPointsAreRequired) {
  constexpr std::string_view kNoPoints = R"({"objects": [{"id": 1, "label": "a"}]})";
  EXPECT_TRUE(ParseSceneGraphJson(kNoPoints).ok());
  ValidationLimits limits;
  limits.require_points = true;
  EXPECT_THAT(ParseError(kNoPoints, limits).message(), HasSubstr("has no points"));
}

// A graph-only scene (annotations without clouds): objects placed by centroid and box.
std::vector<SceneGraph> GraphOnlyScenes() {
  SceneGraph g;
  g.scene_id = "graph-only";
  SceneObject chair = testing::MakePlacedObject(2, "chair", 1.25F);
  chair.attributes = {{"color", {"white"}}};
  SceneObject lamp;  // a centroid, no box
  lamp.id = 5;
  lamp.label = "lamp";
  lamp.centroid = Eigen::Vector3f(-0.1F, 2.F, 1.7F);
  SceneObject floor;  // an axis-aligned box, no centroid
  floor.id = 1;
  floor.label = "floor";
  floor.box = ObjectBox{Eigen::Vector3f(0, 0, -0.01F), Eigen::Vector3f(4, 3, 0.02F),
                        Eigen::Matrix3f::Identity()};
  SceneObject unplaced;  // no geometry at all
  unplaced.id = 9;
  unplaced.label = "picture";
  g.objects = {chair, lamp, floor, unplaced};
  g.relationships = {{2, 1, 15}, {5, 2, 6}};
  return {g};
}

TEST(SceneGraphJson, GraphOnlyScenesRoundTripWithCentroidsAndBoxes) {
  TempDir dir;
  const std::vector<SceneGraph> scenes = GraphOnlyScenes();
  ASSERT_TRUE(WriteSceneGraphJson(dir / "graph.json", scenes).ok());
  auto read = ReadSceneGraphJson(dir / "graph.json");
  ASSERT_TRUE(read.ok()) << read.status().ToString();
  ASSERT_EQ(read->size(), 1U);
  ExpectScenesEqual(scenes[0], (*read)[0]);
  EXPECT_TRUE((*read)[0].IsGraphOnly());
}

TEST(SceneGraphJson, WritesPlacementOnlyWhereSetAndNoEmptyXyz) {
  const std::string text = SceneGraphsToJson(GraphOnlyScenes());
  EXPECT_THAT(text, HasSubstr(R"("centroid": [-0.1, 2, 1.7])"));
  EXPECT_THAT(text, HasSubstr(R"("box": {"centre": [0, 0, -0.01], "size": [4, 3, 0.02]})"));
  EXPECT_THAT(text, HasSubstr(R"("rotation": [)"));  // the chair's box only
  EXPECT_THAT(text, ::testing::Not(HasSubstr("\"xyz\"")));
  // Objects with points are written as before.
  EXPECT_THAT(SceneGraphsToJson(SampleScenes()), ::testing::Not(HasSubstr("centroid")));
}

TEST(SceneGraphJson, ReadsCentroidAndBoxWithTheRotationDefaultingToIdentity) {
  auto scenes = ParseSceneGraphJson(R"({"objects": [
      {"id": 1, "label": "chair", "centroid": [1, 2, 3],
       "box": {"centre": [1, 2, 2.5], "size": [0.5, 0.5, 1]}},
      {"id": 2, "label": "door", "box": {"centre": [0, 0, 1], "size": [1, 0.1, 2],
       "rotation": [0, -1, 0, 1, 0, 0, 0, 0, 1]}}]})");
  ASSERT_TRUE(scenes.ok()) << scenes.status().ToString();
  const SceneGraph& g = (*scenes)[0];
  EXPECT_TRUE(g.IsGraphOnly());
  EXPECT_EQ(*g.objects[0].centroid, Eigen::Vector3f(1, 2, 3));
  EXPECT_EQ(g.objects[0].box->size, Eigen::Vector3f(0.5F, 0.5F, 1));
  EXPECT_EQ(g.objects[0].box->rotation, Eigen::Matrix3f::Identity());
  EXPECT_FALSE(g.objects[1].centroid.has_value());
  // Row by row: the box's x axis (first column) is the world's y axis.
  EXPECT_EQ(g.objects[1].box->rotation.col(0), Eigen::Vector3f(0, 1, 0));
  EXPECT_EQ(ObjectPosition(g.objects[1]), Eigen::Vector3f(0, 0, 1));
}

TEST(SceneGraphJson, RejectsMalformedCentroidsAndBoxesNamingTheObject) {
  EXPECT_THAT(ParseError(R"({"objects": [{"id": 4, "label": "a", "centroid": [1, 2]}]})").message(),
              HasSubstr("objects[0]: object 4: centroid: expected an array of 3 numbers, found an "
                        "array of 2"));
  EXPECT_THAT(
      ParseError(R"({"objects": [{"id": 4, "label": "a", "centroid": [1, "2", 3]}]})").message(),
      HasSubstr("object 4: centroid: value 1 is string, not a number"));
  EXPECT_THAT(ParseError(R"({"objects": [{"id": 4, "label": "a", "box": {"centre": [0, 0, 0]}}]})")
                  .message(),
              HasSubstr("object 4: box: needs \"centre\" and \"size\""));
  EXPECT_THAT(ParseError(R"({"objects": [{"id": 4, "label": "a",
                 "box": {"centre": [0, 0, 0], "size": [1, 1, 1], "rotate": []}}]})")
                  .message(),
              HasSubstr("object 4: box: unknown key \"rotate\""));
  EXPECT_THAT(ParseError(R"({"objects": [{"id": 4, "label": "a",
                 "box": {"centre": [0, 0, 0], "size": [1, 1, 1], "rotation": [1, 0, 0]}}]})")
                  .message(),
              HasSubstr("object 4: box.rotation: expected an array of 9 numbers"));
  EXPECT_THAT(ParseError(R"({"objects": [{"id": 4, "label": "a",
                 "box": {"centre": [0, 0, 0], "size": [1, 1, 1],
                         "rotation": [2, 0, 0, 0, 1, 0, 0, 0, 1]}}]})")
                  .message(),
              HasSubstr("object 4: box rotation is not a rotation"));
  EXPECT_THAT(ParseError(R"({"objects": [{"id": 4, "label": "a",
                 "box": {"centre": [0, 0, 0], "size": [1, -1, 1]}}]})")
                  .message(),
              HasSubstr("object 4: box size must be finite and >= 0"));
}

TEST(SceneGraphJson, WriterRefusesANonFiniteCentroid) {
  TempDir dir;
  std::vector<SceneGraph> scenes = GraphOnlyScenes();
  scenes[0].objects[1].centroid->x() = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(WriteSceneGraphJson(dir / "x.json", scenes).code(), StatusCode::kInvalidArgument);
  EXPECT_FALSE(std::filesystem::exists(dir / "x.json"));
}

TEST(SceneGraphJson, RejectsASceneWithMoreObjectsThanTheLimit) {
  ValidationLimits limits;
  limits.max_objects = 1;
  EXPECT_EQ(ParseError(kOneScene, limits).code(), StatusCode::kResourceExhausted);
}

TEST(SceneGraphJson, TheDocumentedExampleReads) {
  auto scenes = ReadSceneGraphJson(testing::TestData("io/scene-graph-example.json"));
  ASSERT_TRUE(scenes.ok()) << scenes.status().ToString();
  ASSERT_EQ(scenes->size(), 2U);
  const SceneGraph& g = (*scenes)[0];
  EXPECT_EQ(g.objects.size(), 3U);
  EXPECT_EQ(g.objects[0].global_id, 188);
  EXPECT_EQ(g.objects[0].affordances, std::vector<std::string>{"walking on"});
  EXPECT_FALSE(g.objects[2].points.has_color());
  EXPECT_EQ(g.relationships, (std::vector<Relationship>{{2, 1, 15}, {3, 1, 15}, {2, 3, 6}}));
  ASSERT_TRUE(g.scan_cloud.has_value());
  EXPECT_EQ(g.scan_cloud->object_ids.back(), 0);
  EXPECT_FALSE(g.scan_cloud->points.has_color());
  EXPECT_EQ((*scenes)[1].objects[0].points.size(), 2U);
}

TEST(SceneGraphJson, MissingFileIsNotFoundAndNamesTheFile) {
  TempDir dir;
  auto read = ReadSceneGraphJson(dir / "nope.json");
  EXPECT_EQ(read.status().code(), StatusCode::kNotFound);
  EXPECT_THAT(read.status().message(), HasSubstr("nope.json"));
}

TEST(SceneGraphJson, FileErrorsStartWithThePath) {
  TempDir dir;
  testing::WriteRaw(dir / "bad.json", R"({"objects": []})");
  auto read = ReadSceneGraphJson(dir / "bad.json");
  EXPECT_THAT(read.status().message(), ::testing::StartsWith((dir / "bad.json").string() + ": "));
  EXPECT_THAT(read.status().message(), HasSubstr("no objects"));
}

}  // namespace
}  // namespace sgalign
