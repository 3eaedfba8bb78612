#include "sgalign/io/load_any.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "sgalign/io/npy.h"
#include "sgalign/io/ply.h"
#include "sgalign/io/scene_json.h"
#include "tests/io/io_test_util.h"

namespace sgalign {
namespace {

using ::sgalign::testing::ReadRaw;
using ::sgalign::testing::SampleScenes;
using ::sgalign::testing::TempDir;
using ::sgalign::testing::TestData;
using ::sgalign::testing::WriteRaw;
using ::testing::HasSubstr;

constexpr const char* kScanA = "7f30f36c-42f9-27ed-87c6-23ceb65f1f9b";
constexpr const char* kScanB = "7f30f368-42f9-27ed-852b-e6cfc067acea";

// Copies the rscan fixture: JSON files into `json_dir`, scan folders into `scans_dir`.
void CopyFixture(const std::filesystem::path& json_dir, const std::filesystem::path& scans_dir,
                 bool with_relationships = true) {
  std::filesystem::create_directories(json_dir);
  std::filesystem::create_directories(scans_dir);
  std::filesystem::copy_file(TestData("rscan/objects.json"), json_dir / "objects.json");
  if (with_relationships) {
    std::filesystem::copy_file(TestData("rscan/relationships.json"),
                               json_dir / "relationships.json");
  }
  for (const char* scan : {kScanA, kScanB}) {
    std::filesystem::copy(TestData("rscan") / scan, scans_dir / scan,
                          std::filesystem::copy_options::recursive);
  }
}

TEST(LoadAnyInput, ProjectJson) {
  TempDir dir;
  ASSERT_TRUE(WriteSceneGraphJson(dir / "s.json", SampleScenes()).ok());
  auto in = LoadAnyInput(dir / "s.json");
  ASSERT_TRUE(in.ok()) << in.status().ToString();
  EXPECT_EQ(in->format, kFormatSceneGraphJson);
  EXPECT_EQ(in->path, (dir / "s.json").string());
  EXPECT_EQ(in->scenes.size(), 2U);
  EXPECT_FALSE(in->cloud.has_value());
}

TEST(LoadAnyInput, ObjectsJsonFindsRelationshipsAndCloudsNextToIt) {
  auto in = LoadAnyInput(TestData("rscan/objects.json"));
  ASSERT_TRUE(in.ok()) << in.status().ToString();
  EXPECT_EQ(in->format, kFormatRScan);
  ASSERT_EQ(in->scenes.size(), 2U);
  EXPECT_EQ(in->scenes[0].relationships.size(), 4U);
  EXPECT_EQ(in->scenes[1].objects[1].label, "sofa");
}

TEST(LoadAnyInput, RelationshipsJsonFindsObjectsJsonNextToIt) {
  auto in = LoadAnyInput(TestData("rscan/relationships.json"));
  ASSERT_TRUE(in.ok()) << in.status().ToString();
  EXPECT_EQ(in->format, kFormatRScan);
  EXPECT_EQ(in->scenes.size(), 2U);
}

TEST(LoadAnyInput, FindsCloudsUnderAScansFolderAndWorksWithoutRelationships) {
  TempDir dir;
  CopyFixture(dir.path(), dir / "scans", /*with_relationships=*/false);
  auto in = LoadAnyInput(dir / "objects.json");
  ASSERT_TRUE(in.ok()) << in.status().ToString();
  EXPECT_TRUE(in->scenes[0].relationships.empty());
  EXPECT_EQ(in->scenes[0].objects[0].points.size(), 4U);
  ASSERT_FALSE(in->notes.empty());
  EXPECT_THAT(in->notes[0], HasSubstr("no relationships.json"));
}

TEST(LoadAnyInput, FindsCloudsBesideTheJsonFolder) {
  TempDir dir;
  CopyFixture(dir / "files", dir.path());
  auto in = LoadAnyInput(dir / "files" / "objects.json");
  ASSERT_TRUE(in.ok()) << in.status().ToString();
  EXPECT_EQ(in->scenes[1].objects[0].points.size(), 3U);
}

// The benchmark layout: DIR/3DSSG/objects.json and relationships.json, the scan folders in
// DIR/3RScan/<scan>/ (docs/benchmark-data.md).
TEST(LoadAnyInput, FindsCloudsInTheSibling3RScanFolderOfA3DSSGFolder) {
  TempDir dir;
  CopyFixture(dir / "3DSSG", dir / "3RScan");
  auto in = LoadAnyInput(dir / "3DSSG" / "objects.json");
  ASSERT_TRUE(in.ok()) << in.status().ToString();
  EXPECT_EQ(in->format, kFormatRScan);
  ASSERT_EQ(in->scenes.size(), 2U);
  EXPECT_EQ(in->scenes[0].objects[0].points.size(), 4U);
  EXPECT_EQ(in->scenes[1].objects[0].points.size(), 3U);
  EXPECT_EQ(in->scenes[0].relationships.size(), 4U);
  auto rel = LoadAnyInput(dir / "3DSSG" / "relationships.json");
  ASSERT_TRUE(rel.ok()) << rel.status().ToString();
  EXPECT_EQ(rel->scenes.size(), 2U);
  // Without the sibling folder the scans are graphs only, and the notes name where it looked.
  std::filesystem::rename(dir / "3RScan", dir / "elsewhere");
  auto graphs = LoadAnyInput(dir / "3DSSG" / "objects.json");
  ASSERT_TRUE(graphs.ok()) << graphs.status().ToString();
  EXPECT_TRUE(graphs->scenes[0].IsGraphOnly());
  EXPECT_THAT(graphs->notes[1], HasSubstr("/../3RScan"));
}

TEST(LoadAnyInput, AScanWithoutACloudIsAGraphOnlyAndTheNoteSaysWhereItLooked) {
  TempDir dir;
  CopyFixture(dir.path(), dir.path());
  std::filesystem::remove_all(dir / kScanB);
  auto in = LoadAnyInput(dir / "objects.json");
  ASSERT_TRUE(in.ok()) << in.status().ToString();
  EXPECT_FALSE(in->scenes[0].IsGraphOnly());
  EXPECT_TRUE(in->scenes[1].IsGraphOnly());
  EXPECT_FALSE(in->scenes[1].scan_cloud.has_value());
  ASSERT_EQ(in->notes.size(), 2U);
  EXPECT_THAT(in->notes[1], HasSubstr(std::string("scan ") + kScanB + ": no cloud (looked for " +
                                      kScanB + "/labels.instances.align.annotated.v2.ply and " +
                                      kScanB + "/data.npy under " + dir.path().string()));
  EXPECT_THAT(in->notes[1], HasSubstr("): loaded as a graph only"));
}

// 3DSSG annotations downloaded without the 3RScan scans: objects.json and relationships.json.
TEST(LoadAnyInput, ObjectsJsonWithoutCloudsGivesGraphOnlyScenes) {
  TempDir dir;
  std::filesystem::copy_file(TestData("rscan/objects.json"), dir / "objects.json");
  std::filesystem::copy_file(TestData("rscan/relationships.json"), dir / "relationships.json");
  auto in = LoadAnyInput(dir / "objects.json");
  ASSERT_TRUE(in.ok()) << in.status().ToString();
  EXPECT_EQ(in->format, kFormatRScan);
  ASSERT_EQ(in->scenes.size(), 2U);
  const SceneGraph& a = in->scenes[0];
  EXPECT_TRUE(a.IsGraphOnly());
  EXPECT_FALSE(a.scan_cloud.has_value());
  ASSERT_EQ(a.objects.size(), 3U);
  EXPECT_EQ(a.objects[1].label, "chair");
  EXPECT_EQ(a.objects[1].attributes.at("material"), std::vector<std::string>{"plastic"});
  EXPECT_EQ(a.objects[1].nyu40, 5);
  EXPECT_FALSE(a.objects[1].box.has_value());
  EXPECT_EQ(a.relationships,
            (std::vector<Relationship>{{2, 1, 15}, {3, 1, 15}, {2, 3, 6}, {3, 2, 8}}));
  EXPECT_TRUE(in->scenes[1].IsGraphOnly());
  EXPECT_EQ(in->scenes[1].relationships, (std::vector<Relationship>{{2, 1, 6}}));
  ASSERT_EQ(in->notes.size(), 3U);  // the files used, then one per scan
  EXPECT_THAT(in->notes[1], HasSubstr(std::string("scan ") + kScanA + ": no cloud"));
  EXPECT_THAT(in->notes[2], HasSubstr(std::string("scan ") + kScanB + ": no cloud"));
}

TEST(LoadAnyInput, GraphOnlyScansGetBoxesFromTheirSemsegFile) {
  TempDir dir;
  std::filesystem::create_directories(dir / "3DSSG");
  std::filesystem::copy_file(TestData("rscan/objects.json"), dir / "3DSSG" / "objects.json");
  WriteRaw(dir / "3RScan" / kScanA / "semseg.v2.json", R"({"segGroups": [
      {"id": 2, "objectId": 2, "label": "chair", "obb": {"centroid": [0.6, 0.5, 0.45],
       "axesLengths": [0.5, 0.5, 0.9], "normalizedAxes": [0, 1, 0, -1, 0, 0, 0, 0, 1]}},
      {"id": 3, "objectId": 3, "label": "table", "obb": {"centroid": [1.5, 1.5, 0.375],
       "axesLengths": [1, 1, 0.75], "normalizedAxes": [1, 0, 0, 0, 1, 0, 0, 0, 1]}},
      {"id": 40, "objectId": 40, "label": "not in objects.json", "obb": {"centroid": [0, 0, 0],
       "axesLengths": [1, 1, 1], "normalizedAxes": [1, 0, 0, 0, 1, 0, 0, 0, 1]}}]})");
  auto in = LoadAnyInput(dir / "3DSSG" / "objects.json");
  ASSERT_TRUE(in.ok()) << in.status().ToString();
  const SceneGraph& a = in->scenes[0];
  EXPECT_FALSE(a.objects[0].box.has_value());  // the floor has no segGroup
  ASSERT_TRUE(a.objects[1].box.has_value());
  EXPECT_EQ(a.objects[1].box->centre, Eigen::Vector3f(0.6F, 0.5F, 0.45F));
  EXPECT_EQ(a.objects[1].box->size, Eigen::Vector3f(0.5F, 0.5F, 0.9F));
  EXPECT_EQ(a.objects[1].box->rotation.col(0), Eigen::Vector3f(0, 1, 0));
  EXPECT_EQ(a.objects[1].centroid, a.objects[1].box->centre);
  EXPECT_EQ(ObjectPosition(a.objects[2]), Eigen::Vector3f(1.5F, 1.5F, 0.375F));
  EXPECT_FALSE(in->scenes[1].objects[0].box.has_value());  // no semseg for the second scan
  bool noted = false;
  for (const std::string& note : in->notes) {
    noted = noted ||
            note.find(std::string("scan ") + kScanA + ": boxes of 2 of 3 objects from " +
                      (dir / "3DSSG" / ".." / "3RScan" / kScanA / "semseg.v2.json").string()) !=
                std::string::npos;
  }
  EXPECT_TRUE(noted) << ::testing::PrintToString(in->notes);
}

TEST(LoadAnyInput, AMalformedSemsegFileIsAnErrorNamingIt) {
  TempDir dir;
  std::filesystem::copy_file(TestData("rscan/objects.json"), dir / "objects.json");
  const std::filesystem::path semseg = dir / kScanB / "semseg.v2.json";
  WriteRaw(semseg, R"({"segGroups": [{"objectId": 1, "obb": {"centroid": [0, 0, 0],
      "axesLengths": [1, 1, 1], "normalizedAxes": [1, 0, 0]}}]})");
  auto in = LoadAnyInput(dir / "objects.json");
  EXPECT_EQ(in.status().code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(in.status().message(),
              HasSubstr(semseg.string() + ": segGroups[0]: object 1: obb.normalizedAxes: "
                                          "expected an array of 9 numbers"));
}

TEST(LoadAnyInput, NodeLinkJsonIsDetectedByContent) {
  TempDir dir;
  WriteRaw(dir / "hydra-export.txt", R"({"directed": true, "multigraph": false, "graph": {},
      "nodes": [{"id": 0, "label": "chair"}, {"id": 1, "label": "floor"}],
      "links": [{"source": 0, "target": 1, "type": "standing_on"}]})");
  auto in = LoadAnyInput(dir / "hydra-export.txt");
  ASSERT_TRUE(in.ok()) << in.status().ToString();
  EXPECT_EQ(in->format, kFormatNodeLink);
  ASSERT_EQ(in->scenes.size(), 1U);
  EXPECT_EQ(in->scenes[0].scene_id, "hydra-export");
  EXPECT_TRUE(in->scenes[0].IsGraphOnly());
  EXPECT_EQ(in->scenes[0].relationships, (std::vector<Relationship>{{0, 1, 15}}));
  WriteRaw(dir / "bad.json", R"({"nodes": [{"id": 0}], "edges": []})");
  EXPECT_THAT(LoadAnyInput(dir / "bad.json").status().message(),
              HasSubstr((dir / "bad.json").string() + ": node 0: no label"));
}

TEST(LoadAnyInput, LabelledPlyIsOneSceneNamedAfterItsScanFolder) {
  auto in = LoadAnyInput(
      TestData(std::string("rscan/") + kScanA + "/labels.instances.align.annotated.v2.ply"));
  ASSERT_TRUE(in.ok()) << in.status().ToString();
  EXPECT_EQ(in->format, kFormatLabelledPly);
  ASSERT_EQ(in->scenes.size(), 1U);
  const SceneGraph& g = in->scenes[0];
  EXPECT_EQ(g.scene_id, kScanA);
  ASSERT_EQ(g.objects.size(), 4U);  // ids 1, 2, 3, 9; the unlabelled point is in no object
  // Labels are the NYU40 names of the objects' class ids (no objects.json to name them).
  EXPECT_EQ(g.objects[0].label, "floor");
  EXPECT_EQ(g.objects[1].label, "chair");
  EXPECT_EQ(g.objects[2].label, "table");
  EXPECT_EQ(g.objects[3].label, "otherprop");
  EXPECT_EQ(g.objects[3].id, 9);
  EXPECT_EQ(g.objects[3].rio27, 27);
  EXPECT_EQ(g.scan_cloud->points.size(), 12U);
}

TEST(LoadAnyInput, DataNpyIsOneScene) {
  auto in = LoadAnyInput(TestData(std::string("rscan/") + kScanB + "/data.npy"));
  ASSERT_TRUE(in.ok()) << in.status().ToString();
  EXPECT_EQ(in->format, kFormatSubscanNpy);
  EXPECT_EQ(in->scenes[0].scene_id, kScanB);
  ASSERT_EQ(in->scenes[0].objects.size(), 2U);
  EXPECT_EQ(in->scenes[0].objects[0].label, "wall");  // NYU40 1
  EXPECT_EQ(in->scenes[0].objects[1].label, "sofa");  // NYU40 6
}

TEST(LoadAnyInput, PlainPlyAndPointArrayNpyAreCloudsOnly) {
  TempDir dir;
  PointCloud cloud;
  cloud.xyz = {{1, 2, 3}, {4, 5, 6}};
  ASSERT_TRUE(WritePointCloudPly(dir / "c.ply", cloud).ok());
  auto ply = LoadAnyInput(dir / "c.ply");
  ASSERT_TRUE(ply.ok()) << ply.status().ToString();
  EXPECT_EQ(ply->format, kFormatPly);
  EXPECT_TRUE(ply->scenes.empty());
  ASSERT_TRUE(ply->cloud.has_value());
  EXPECT_EQ(ply->cloud->xyz[1], Eigen::Vector3f(4, 5, 6));

  ASSERT_TRUE(WriteNpyFloat32(dir / "p.bin", {2, 3}, std::vector<float>{1, 2, 3, 4, 5, 6}).ok());
  auto npy = LoadAnyInput(dir / "p.bin");  // detected by content, not extension
  ASSERT_TRUE(npy.ok()) << npy.status().ToString();
  EXPECT_EQ(npy->format, kFormatPointsNpy);
  EXPECT_EQ(npy->cloud->xyz[1], Eigen::Vector3f(4, 5, 6));
}

TEST(LoadAnyInput, RejectsNaNInAPlainCloud) {
  TempDir dir;
  WriteRaw(dir / "n.ply",
           "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\n"
           "property float y\nproperty float z\nend_header\n0 0 0\n1 nan 1\n");
  auto in = LoadAnyInput(dir / "n.ply");
  EXPECT_EQ(in.status().code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(in.status().message(), HasSubstr("n.ply: point 1 has a non-finite coordinate"));
}

TEST(LoadAnyInput, RejectsUnknownEmptyAndMissingFiles) {
  TempDir dir;
  WriteRaw(dir / "x.txt", "hello");
  EXPECT_THAT(LoadAnyInput(dir / "x.txt").status().message(),
              HasSubstr("unrecognised file format"));
  WriteRaw(dir / "e.json", "");
  EXPECT_THAT(LoadAnyInput(dir / "e.json").status().message(), HasSubstr("empty file"));
  auto missing = LoadAnyInput(dir / "gone.ply");
  EXPECT_EQ(missing.status().code(), StatusCode::kNotFound);
  EXPECT_THAT(missing.status().message(), HasSubstr("gone.ply"));
  EXPECT_EQ(LoadAnyInput(dir.path()).status().code(), StatusCode::kInvalidArgument);
}

TEST(LoadAnyInput, PassesTruncationErrorsThrough) {
  auto in = LoadAnyInput(TestData("io/truncated.ply"));
  EXPECT_EQ(in.status().code(), StatusCode::kDataLoss);
  EXPECT_THAT(in.status().message(), HasSubstr("expected 1200 bytes of vertex data, found 800"));
}

}  // namespace
}  // namespace sgalign
