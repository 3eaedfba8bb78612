#include "sgalign/io/rscan.h"

#include <cmath>
#include <limits>

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <Eigen/LU>

#include "sgalign/io/labelled_cloud.h"
#include "sgalign/io/npy.h"
#include "sgalign/io/ply.h"
#include "tests/io/io_test_util.h"

namespace sgalign {
namespace {

using ::sgalign::testing::ExpectObjectsEqual;
using ::sgalign::testing::ExpectScenesEqual;
using ::sgalign::testing::ReadRaw;
using ::sgalign::testing::SampleScenes;
using ::sgalign::testing::TempDir;
using ::sgalign::testing::TestData;
using ::sgalign::testing::WriteRaw;
using ::testing::HasSubstr;

constexpr const char* kScanA = "7f30f36c-42f9-27ed-87c6-23ceb65f1f9b";
constexpr const char* kScanB = "7f30f368-42f9-27ed-852b-e6cfc067acea";

// objects.json for one scan "s" with the given objects array, and its cloud (labelled PLY).
struct OneScan {
  TempDir dir;
  explicit OneScan(std::string_view objects, std::string_view relationships = "[]",
                   std::string_view cloud_rows = "0 0 0 1\n1 1 1 2\n") {
    WriteRaw(dir / "objects.json",
             fmt::format(R"({{"scans": [{{"scan": "s", "objects": {}}}]}})", objects));
    WriteRaw(dir / "relationships.json",
             fmt::format(R"({{"scans": [{{"scan": "s", "relationships": {}}}]}})", relationships));
    std::size_t rows = 0;
    for (char c : cloud_rows) rows += c == '\n' ? 1 : 0;
    WriteRaw(dir / "s" / "labels.instances.align.annotated.v2.ply",
             fmt::format("ply\nformat ascii 1.0\nelement vertex {}\nproperty float x\n"
                         "property float y\nproperty float z\nproperty ushort objectId\n"
                         "end_header\n{}",
                         rows, cloud_rows));
  }
  StatusOr<std::vector<SceneGraph>> Load(const RScanLoadOptions& options = {}) const {
    return LoadRScanRoot(dir / "objects.json", dir / "relationships.json", dir.path(), options);
  }
};

constexpr std::string_view kTwoObjects =
    R"([{"id": "1", "label": "floor"}, {"id": "2", "label": "chair"}])";

TEST(RScan, LoadsTheHandWrittenFixtureFromAPlyAndADataNpy) {
  auto scenes = LoadRScanRoot(TestData("rscan/objects.json"), TestData("rscan/relationships.json"),
                              TestData("rscan"));
  ASSERT_TRUE(scenes.ok()) << scenes.status().ToString();
  ASSERT_EQ(scenes->size(), 2U);

  const SceneGraph& a = (*scenes)[0];
  EXPECT_EQ(a.scene_id, kScanA);
  ASSERT_EQ(a.objects.size(), 3U);
  const SceneObject& chair = a.objects[1];
  EXPECT_EQ(chair.id, 2);
  EXPECT_EQ(chair.label, "chair");
  EXPECT_EQ(chair.global_id, 5);
  EXPECT_EQ(chair.nyu40, 5);
  EXPECT_EQ(chair.eigen13, 4);
  EXPECT_EQ(chair.rio27, 5);
  EXPECT_EQ(chair.ply_color, "#bcbd22");
  EXPECT_EQ(chair.attributes.at("material"), std::vector<std::string>{"plastic"});
  EXPECT_EQ(chair.affordances, std::vector<std::string>{"sitting"});
  EXPECT_EQ(chair.points.size(), 3U);
  EXPECT_EQ(chair.points.rgb[0], (Rgb{188, 189, 34}));
  EXPECT_EQ(a.objects[0].points.size(), 4U);
  EXPECT_EQ(a.objects[2].points.xyz[2], Eigen::Vector3f(1.5F, 1.75F, 0.75F));
  // Both "split" entries of the scan, the shared relationship once.
  EXPECT_EQ(a.relationships,
            (std::vector<Relationship>{{2, 1, 15}, {3, 1, 15}, {2, 3, 6}, {3, 2, 8}}));
  ASSERT_TRUE(a.scan_cloud.has_value());
  EXPECT_EQ(a.scan_cloud->points.size(), 12U);  // with the unlabelled point and object 9
  EXPECT_EQ(a.scan_cloud->object_ids.back(), 9);

  const SceneGraph& b = (*scenes)[1];
  EXPECT_EQ(b.scene_id, kScanB);
  ASSERT_EQ(b.objects.size(), 2U);
  EXPECT_EQ(b.objects[0].label, "wall");
  EXPECT_EQ(b.objects[0].points.size(), 3U);
  EXPECT_EQ(b.objects[1].points.size(), 2U);
  EXPECT_EQ(b.objects[1].affordances, (std::vector<std::string>{"sitting", "lying"}));
  EXPECT_EQ(b.relationships, (std::vector<Relationship>{{2, 1, 6}}));
}

TEST(RScan, WrittenFilesAndCloudsLoadBackAsTheSameGraphs) {
  TempDir dir;
  std::vector<SceneGraph> scenes = SampleScenes();
  for (SceneObject& o : scenes[1].objects) {  // data.npy always stores colour
    o.points.rgb.assign(o.points.size(), Rgb{9, 8, 7});
  }
  ASSERT_TRUE(WriteRScanObjectsJson(dir / "objects.json", scenes).ok());
  ASSERT_TRUE(WriteRScanRelationshipsJson(dir / "relationships.json", scenes).ok());
  std::filesystem::create_directories(dir / "scan-a");
  std::filesystem::create_directories(dir / "scan-b");
  ASSERT_TRUE(WriteLabelledPly(dir / "scan-a" / "labels.instances.align.annotated.v2.ply",
                               LabelledCloudFromSceneGraph(scenes[0]))
                  .ok());
  ASSERT_TRUE(
      WriteSubscanNpy(dir / "scan-b" / "data.npy", LabelledCloudFromSceneGraph(scenes[1])).ok());

  auto loaded = LoadRScanRoot(dir / "objects.json", dir / "relationships.json", dir.path());
  ASSERT_TRUE(loaded.ok()) << loaded.status().ToString();
  ASSERT_EQ(loaded->size(), 2U);
  ExpectScenesEqual(scenes[0], (*loaded)[0]);
  const SceneGraph& b = (*loaded)[1];
  ASSERT_EQ(b.objects.size(), scenes[1].objects.size());
  for (std::size_t k = 0; k < b.objects.size(); ++k) {
    ExpectObjectsEqual(scenes[1].objects[k], b.objects[k]);
  }
  EXPECT_EQ(b.relationships, scenes[1].relationships);
}

TEST(RScan, WritersUseThe3DssgStyle) {
  TempDir dir;
  ASSERT_TRUE(WriteRScanObjectsJson(dir / "objects.json", SampleScenes()).ok());
  ASSERT_TRUE(WriteRScanRelationshipsJson(dir / "relationships.json", SampleScenes()).ok());
  const std::string objects = ReadRaw(dir / "objects.json");
  EXPECT_THAT(objects, HasSubstr(R"("id": "4")"));
  EXPECT_THAT(objects, HasSubstr(R"("global_id": "5")"));
  EXPECT_THAT(objects, HasSubstr(R"("nyu40": "5")"));
  EXPECT_THAT(ReadRaw(dir / "relationships.json"), HasSubstr(R"("standing on")"));

  std::vector<SceneGraph> bad = SampleScenes();
  bad[0].relationships[0].predicate = 77;
  EXPECT_EQ(WriteRScanRelationshipsJson(dir / "r2.json", bad).code(), StatusCode::kInvalidArgument);
}

TEST(RScan, IdsAndClassNumbersMayBeNumbers) {
  OneScan scan(R"([{"id": 1, "label": "floor", "global_id": 188, "nyu40": 2},
                   {"id": "2", "label": "chair", "global_id": "", "rio27": "5"}])",
               R"([["2", "1", "15", "standing on"]])");
  auto scenes = scan.Load();
  ASSERT_TRUE(scenes.ok()) << scenes.status().ToString();
  EXPECT_EQ((*scenes)[0].objects[0].global_id, 188);
  EXPECT_EQ((*scenes)[0].objects[1].global_id, 0);
  EXPECT_EQ((*scenes)[0].objects[1].rio27, 5);
  EXPECT_EQ((*scenes)[0].relationships, (std::vector<Relationship>{{2, 1, 15}}));
}

TEST(RScan, PredicateIndexAndNameMustAgree) {
  OneScan scan(kTwoObjects, R"([[2, 1, 15, "lying on"]])");
  Status s = scan.Load().status();
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(),
              HasSubstr("relationships.json: scan s: relationship 0: predicate index "
                        "15 is \"standing on\" but the name says \"lying on\" (index 16)"));
}

TEST(RScan, RejectsAnUnknownPredicateNameOrIndex) {
  EXPECT_THAT(OneScan(kTwoObjects, R"([[2, 1, 15, "hovering over"]])").Load().status().message(),
              HasSubstr("unknown predicate name \"hovering over\""));
  EXPECT_THAT(OneScan(kTwoObjects, R"([[2, 1, 41, "standing on"]])").Load().status().message(),
              HasSubstr("predicate index 41 is outside 0..40"));
}

TEST(RScan, RejectsARelationshipToAnUnknownObject) {
  Status s = OneScan(kTwoObjects, R"([[42, 1, 15, "standing on"]])").Load().status();
  EXPECT_THAT(s.message(), HasSubstr("scene s: relationship 0: subject 42 is not an object"));
}

TEST(RScan, RejectsDuplicateObjectIds) {
  Status s =
      OneScan(R"([{"id": "1", "label": "floor"}, {"id": "1", "label": "chair"}])").Load().status();
  EXPECT_THAT(s.message(), HasSubstr("duplicate object id 1"));
}

TEST(RScan, RejectsBadIdsNamingTheScanAndObject) {
  Status s = OneScan(R"([{"id": "1", "label": "floor"}, {"id": "twelve", "label": "chair"}])")
                 .Load()
                 .status();
  EXPECT_THAT(s.message(), HasSubstr("objects.json: scan s: objects[1]: id: \"twelve\" is not"));
}

TEST(RScan, MissingCloudFileIsNotFoundNamingIt) {
  OneScan scan(kTwoObjects);
  std::filesystem::remove_all(scan.dir / "s");
  Status s = scan.Load().status();
  EXPECT_EQ(s.code(), StatusCode::kNotFound);
  EXPECT_THAT(s.message(), HasSubstr("scan s: cloud file"));
  EXPECT_THAT(s.message(), HasSubstr("s/labels.instances.align.annotated.v2.ply does not exist"));
}

TEST(RScan, AnEmptyCloudPathLoadsTheScanAsAGraphOnly) {
  OneScan scan(R"([{"id": "1", "label": "floor", "attributes": {"color": ["gray"]}},
                   {"id": "2", "label": "chair"}])",
               R"([[2, 1, 15, "standing on"]])");
  std::filesystem::remove_all(scan.dir / "s");
  auto scenes = LoadRScanScenes(scan.dir / "objects.json", scan.dir / "relationships.json",
                                [](const std::string&) { return std::filesystem::path(); });
  ASSERT_TRUE(scenes.ok()) << scenes.status().ToString();
  const SceneGraph& g = (*scenes)[0];
  EXPECT_TRUE(g.IsGraphOnly());
  EXPECT_FALSE(g.scan_cloud.has_value());
  EXPECT_EQ(g.objects[0].attributes.at("color"), std::vector<std::string>{"gray"});
  EXPECT_EQ(g.relationships, (std::vector<Relationship>{{2, 1, 15}}));
  RScanLoadOptions options;
  options.limits.require_points = true;
  EXPECT_THAT(LoadRScanScenes(
                  scan.dir / "objects.json", {},
                  [](const std::string&) { return std::filesystem::path(); }, options)
                  .status()
                  .message(),
              HasSubstr("object 1 (floor) has no points"));
}

// A semseg.v2.json as 3RScan writes it (extra keys included), with the given segGroups.
std::string Semseg(std::string_view groups) {
  return fmt::format(R"({{"sceneId": "tangonet.s", "appId": "stk.v1.0.0", "segGroups": {},
                         "segmentsFile": "mesh.refined.0.010000.segs.v2.json"}})",
                     groups);
}

constexpr std::string_view kChairGroup = R"({"id": 2, "objectId": 2, "partId": 2, "index": 1,
    "label": "chair", "segments": [4, 8], "dominantNormal": [0, 0, 1],
    "obb": {"centroid": [1.5, -0.25, 0.45], "axesLengths": [0.6, 0.5, 0.9],
            "normalizedAxes": [0.707107, 0.707107, 0, -0.707107, 0.707107, 0, 0, 0, 1],
            "min": [1, -1, 0], "max": [2, 0.5, 0.9]}})";

TEST(RScan, SemsegBoxesHaveTheCentroidLengthsAndAxesOfTheObb) {
  TempDir dir;
  WriteRaw(
      dir / "semseg.v2.json",
      Semseg(fmt::format(R"([{}, {{"id": 7, "label": "wall", "segments": [1]}}])", kChairGroup)));
  auto boxes = ReadRScanSemsegBoxes(dir / "semseg.v2.json");
  ASSERT_TRUE(boxes.ok()) << boxes.status().ToString();
  ASSERT_EQ(boxes->size(), 1U);  // the wall has no obb
  const ObjectBox& b = boxes->at(2);
  EXPECT_EQ(b.centre, Eigen::Vector3f(1.5F, -0.25F, 0.45F));
  EXPECT_EQ(b.size, Eigen::Vector3f(0.6F, 0.5F, 0.9F));
  // Columns are the axes, re-orthonormalised from the six printed digits.
  EXPECT_TRUE(b.rotation.col(0).isApprox(Eigen::Vector3f(0.707107F, 0.707107F, 0), 1e-5F));
  EXPECT_TRUE(b.rotation.col(1).isApprox(Eigen::Vector3f(-0.707107F, 0.707107F, 0), 1e-5F));
  EXPECT_TRUE((b.rotation.transpose() * b.rotation).isIdentity(1e-6F));
  EXPECT_NEAR(b.rotation.determinant(), 1.F, 1e-6F);
}

TEST(RScan, SemsegLeftHandedAxesDescribeTheSameBoxWithTheThirdAxisNegated) {
  TempDir dir;
  WriteRaw(dir / "semseg.v2.json", Semseg(R"([{"objectId": 3, "obb": {"centroid": [0, 0, 0],
      "axesLengths": [1, 2, 3], "normalizedAxes": [1, 0, 0, 0, 1, 0, 0, 0, -1]}}])"));
  auto boxes = ReadRScanSemsegBoxes(dir / "semseg.v2.json");
  ASSERT_TRUE(boxes.ok()) << boxes.status().ToString();
  EXPECT_EQ(boxes->at(3).rotation, Eigen::Matrix3f::Identity());
}

TEST(RScan, SemsegErrorsNameTheFileAndTheGroup) {
  TempDir dir;
  const std::filesystem::path file = dir / "semseg.v2.json";
  auto error = [&](std::string_view text) {
    WriteRaw(file, text);
    return ReadRScanSemsegBoxes(file).status();
  };
  Status s = error(Semseg(R"([{"objectId": 3, "obb": {"centroid": [0, 0, 0],
      "axesLengths": [1, 2, 3], "normalizedAxes": [1, 0, 0, 1, 0, 0, 0, 0, 1]}}])"));
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(),
              HasSubstr(file.string() + ": segGroups[0]: object 3: "
                                        "obb.normalizedAxes: the three axes are not orthonormal"));
  s = error(Semseg(R"([{"objectId": 3, "obb": {"centroid": [0, 0], "axesLengths": [1, 2, 3],
      "normalizedAxes": [1, 0, 0, 0, 1, 0, 0, 0, 1]}}])"));
  EXPECT_THAT(s.message(), HasSubstr("segGroups[0]: object 3: obb.centroid: expected an array of "
                                     "3 numbers"));
  s = error(Semseg(R"([{"objectId": 3, "obb": {"centroid": [0, 0, 0], "axesLengths": [1, -2, 3],
      "normalizedAxes": [1, 0, 0, 0, 1, 0, 0, 0, 1]}}])"));
  EXPECT_THAT(s.message(), HasSubstr("lengths >= 0"));
  s = error(Semseg(fmt::format("[{}, {}]", kChairGroup, kChairGroup)));
  EXPECT_THAT(s.message(), HasSubstr("segGroups[1]: object 2 has a box already"));
  s = error(R"({"segGroup": []})");
  EXPECT_THAT(s.message(), HasSubstr(file.string() + ": expected {\"segGroups\": [...]}"));
  s = error(R"({"segGroups": [)");
  EXPECT_THAT(s.message(), HasSubstr(file.string() + ": JSON syntax error"));
}

TEST(RScan, ObjectsWithoutPointsAreRefusedOnlyWhenPointsAreRequired) {
  OneScan scan(R"([{"id": "1", "label": "floor"}, {"id": "5", "label": "lamp"}])");
  auto scenes = scan.Load();
  ASSERT_TRUE(scenes.ok()) << scenes.status().ToString();
  EXPECT_TRUE((*scenes)[0].objects[1].points.empty());
  RScanLoadOptions options;
  options.limits.require_points = true;
  EXPECT_THAT(scan.Load(options).status().message(), HasSubstr("object 5 (lamp) has no points"));
}

TEST(RScan, RejectsNaNPointsInTheCloud) {
  OneScan scan(kTwoObjects, "[]", "0 0 0 1\nnan 1 1 2\n");
  Status s = scan.Load().status();
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("object 2: point 0 has a non-finite coordinate"));
}

TEST(RScan, RejectsScanIdsThatEscapeTheRoot) {
  TempDir dir;
  WriteRaw(dir / "objects.json", R"({"scans": [{"scan": "../etc", "objects": []}]})");
  Status s = LoadRScanRoot(dir / "objects.json", {}, dir.path()).status();
  EXPECT_THAT(s.message(), HasSubstr("scan id \"../etc\" cannot name a scan folder"));
}

TEST(RScan, ScanCloudIsOptional) {
  OneScan scan(kTwoObjects);
  RScanLoadOptions options;
  options.keep_scan_cloud = false;
  auto scenes = scan.Load(options);
  ASSERT_TRUE(scenes.ok()) << scenes.status().ToString();
  EXPECT_FALSE((*scenes)[0].scan_cloud.has_value());
}

TEST(RScan, RejectsMalformedJsonNamingTheFile) {
  OneScan scan(kTwoObjects);
  WriteRaw(scan.dir / "relationships.json", R"({"scans": [{"scan": "s", "relationships": [[1, 2)");
  Status s = scan.Load().status();
  EXPECT_THAT(s.message(), HasSubstr("relationships.json: JSON syntax error"));
  WriteRaw(scan.dir / "objects.json", R"({"scan": []})");
  EXPECT_THAT(scan.Load().status().message(),
              HasSubstr("objects.json: expected {\"scans\": [...]}"));
}

TEST(RScan, CloudPathFallsBackToDataNpy) {
  TempDir dir;
  EXPECT_EQ(RScanCloudPath(dir.path(), "x"), dir / "x" / "labels.instances.align.annotated.v2.ply");
  WriteRaw(dir / "x" / "data.npy", "");
  EXPECT_EQ(RScanCloudPath(dir.path(), "x"), dir / "x" / "data.npy");
}

}  // namespace
}  // namespace sgalign
