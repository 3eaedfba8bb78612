// The benchmark reader (LoadBenchmarkSplit, LoadBenchmarkScans, LoadScanIndex and the list and
// pair files) on a generated tiny benchmark and on hand-written broken files.
#include "sgalign/dataset/benchmark_dataset.h"

#include <algorithm>
#include <filesystem>
#include <set>
#include <string>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "sgalign/core/validation.h"
#include "sgalign/io/file_io.h"
#include "tests/generator/generated_benchmark.h"

namespace sgalign {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;
using testing::TinyBenchmark;

constexpr GraphSet kAllSets[] = {GraphSet::kGroundTruth, GraphSet::kRelationshipsRemoved,
                                 GraphSet::kObjectsRemoved, GraphSet::kRelationshipsAndObjectsRemoved,
                                 GraphSet::kWrongLabels, GraphSet::kWrongLabelsAndRelationships,
                                 GraphSet::kPredicted};

TEST(GraphSetNames, RoundTripAndUnknownIsInvalidArgument) {
  for (GraphSet set : kAllSets) {
    auto back = GraphSetFromName(GraphSetName(set));
    ASSERT_TRUE(back.ok());
    EXPECT_EQ(*back, set);
  }
  EXPECT_EQ(GraphSetName(GraphSet::kWrongLabelsAndRelationships), "wrong_labels_rels");
  auto bad = GraphSetFromName("noisy");
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().code(), StatusCode::kInvalidArgument);
}

TEST(LoadBenchmarkSplit, LoadsEverySplitWithPairsAndMovedTransforms) {
  const TinyBenchmark& bench = TinyBenchmark::Get();
  ASSERT_TRUE(bench.ok());
  for (const char* split : {"train", "val", "test"}) {
    auto data = LoadBenchmarkSplit(bench.root(), split);
    ASSERT_TRUE(data.ok()) << data.status().ToString();
    const auto& counts = bench.summary().splits.at(split);
    EXPECT_EQ(data->split, split);
    EXPECT_EQ(static_cast<int>(data->subscenes.size()), counts.subscenes);
    EXPECT_EQ(static_cast<int>(data->pairs.size()), counts.pairs);
    EXPECT_EQ(static_cast<int>(data->non_overlapping_pairs.size()), counts.non_overlapping_pairs);
    EXPECT_EQ(data->moved_transforms.size(), data->subscenes.size());
    for (std::size_t i = 0; i < data->subscenes.size(); ++i) {
      const SceneGraph& g = data->subscenes[i];
      EXPECT_EQ(data->index.at(g.scene_id), i);
      EXPECT_TRUE(ValidateSceneGraph(g).ok());
      ASSERT_TRUE(g.scan_cloud.has_value()) << "kept by default";
    }
    for (const SubscenePair& p : data->pairs) {
      ASSERT_TRUE(data->index.count(p.src_id) && data->index.count(p.ref_id));
      EXPECT_FALSE(p.anchor_ids.empty());
      const SceneGraph& src = data->subscenes[data->index.at(p.src_id)];
      const SceneGraph& ref = data->subscenes[data->index.at(p.ref_id)];
      for (std::int32_t id : p.anchor_ids) {
        EXPECT_NE(src.FindObject(id), nullptr);
        EXPECT_NE(ref.FindObject(id), nullptr);
      }
    }
  }
}

TEST(LoadBenchmarkSplit, LoadsEveryNoiseSetAndThePredictedGraphsOfTheTestSplit) {
  const TinyBenchmark& bench = TinyBenchmark::Get();
  ASSERT_TRUE(bench.ok());
  auto gt = LoadBenchmarkSplit(bench.root(), "test");
  ASSERT_TRUE(gt.ok());
  for (GraphSet set : kAllSets) {
    auto data = LoadBenchmarkSplit(bench.root(), "test", set);
    ASSERT_TRUE(data.ok()) << GraphSetName(set) << ": " << data.status().ToString();
    EXPECT_EQ(data->subscenes.size(), gt->subscenes.size()) << GraphSetName(set);
    EXPECT_FALSE(data->pairs.empty()) << GraphSetName(set);
    EXPECT_LE(data->pairs.size(), gt->pairs.size()) << GraphSetName(set);
    // Anchors are filtered to objects still in both graphs.
    for (const SubscenePair& p : data->pairs) {
      const SceneGraph& src = data->subscenes[data->index.at(p.src_id)];
      const SceneGraph& ref = data->subscenes[data->index.at(p.ref_id)];
      ASSERT_FALSE(p.anchor_ids.empty());
      for (std::int32_t id : p.anchor_ids) {
        EXPECT_NE(src.FindObject(id), nullptr) << GraphSetName(set);
        EXPECT_NE(ref.FindObject(id), nullptr) << GraphSetName(set);
      }
    }
  }
  auto removed = LoadBenchmarkSplit(bench.root(), "test", GraphSet::kObjectsRemoved);
  ASSERT_TRUE(removed.ok());
  std::size_t gt_objects = 0, left = 0;
  for (const auto& g : gt->subscenes) gt_objects += g.objects.size();
  for (const auto& g : removed->subscenes) left += g.objects.size();
  EXPECT_LT(left, gt_objects);
}

TEST(LoadBenchmarkSplit, NoiseSetsOfOtherSplitsAreNotFoundAndBadSplitsInvalid) {
  const TinyBenchmark& bench = TinyBenchmark::Get();
  ASSERT_TRUE(bench.ok());
  auto train_noise = LoadBenchmarkSplit(bench.root(), "train", GraphSet::kWrongLabels);
  ASSERT_FALSE(train_noise.ok());
  EXPECT_EQ(train_noise.status().code(), StatusCode::kNotFound);
  auto bad = LoadBenchmarkSplit(bench.root(), "validation");
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().code(), StatusCode::kInvalidArgument);
  TempDir empty("sgalign-empty-bench");
  auto missing = LoadBenchmarkSplit(empty.path(), "test");
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.status().code(), StatusCode::kNotFound);
}

TEST(LoadBenchmarkSplit, WithoutScanCloudsKeepsObjectPointsOnly) {
  const TinyBenchmark& bench = TinyBenchmark::Get();
  ASSERT_TRUE(bench.ok());
  BenchmarkLoadOptions options;
  options.keep_scan_cloud = false;
  auto data = LoadBenchmarkSplit(bench.root(), "val", GraphSet::kGroundTruth, options);
  ASSERT_TRUE(data.ok());
  ASSERT_FALSE(data->subscenes.empty());
  for (const SceneGraph& g : data->subscenes) {
    EXPECT_FALSE(g.scan_cloud.has_value());
    EXPECT_GT(g.TotalObjectPoints(), 0U);
  }
}

// A pair naming a sub-scene the split does not have is an error naming the file, not a crash.
TEST(LoadBenchmarkSplit, PairNamingAnUnknownSubsceneIsInvalidArgument) {
  const TinyBenchmark& bench = TinyBenchmark::Get();
  ASSERT_TRUE(bench.ok());
  TempDir copy("sgalign-bench-copy");
  fs::copy(bench.root() / "subscenes", copy.path() / "subscenes", fs::copy_options::recursive);
  ASSERT_TRUE(WriteFileAtomically(copy.path() / "subscenes" / "anchors_val.json",
                                  R"([{"src": "nope_0", "ref": "nope_1", "overlap": 0.5, "anchorIds": [1]}])")
                  .ok());
  auto data = LoadBenchmarkSplit(copy.path(), "val");
  ASSERT_FALSE(data.ok());
  EXPECT_EQ(data.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(data.status().message().find("anchors_val.json"), std::string::npos) << data.status().message();
  // A sub-scene without a moved transform.
  ASSERT_TRUE(WriteFileAtomically(copy.path() / "subscenes" / "anchors_val.json", "[]").ok());
  ASSERT_TRUE(WriteFileAtomically(copy.path() / "subscenes" / "moved_transforms.json", "{}").ok());
  auto no_transform = LoadBenchmarkSplit(copy.path(), "val");
  ASSERT_FALSE(no_transform.ok());
  EXPECT_NE(no_transform.status().message().find("no transform"), std::string::npos);
}

TEST(TransformedSceneGraph, MapsObjectAndCloudPointsRigidly) {
  SceneGraph g;
  g.scene_id = "s";
  SceneObject o;
  o.id = 1;
  o.label = "chair";
  o.points.xyz = {Eigen::Vector3f(1, 0, 0), Eigen::Vector3f(0, 2, 0)};
  g.objects.push_back(o);
  g.relationships.push_back({1, 1, 2});
  g.scan_cloud = ScanCloud{};
  g.scan_cloud->points.xyz = {Eigen::Vector3f(0, 0, 1)};
  Eigen::Affine3f t = Eigen::Translation3f(1, 2, 3) * Eigen::AngleAxisf(0.5F * 3.14159265F, Eigen::Vector3f::UnitZ());
  const SceneGraph moved = TransformedSceneGraph(g, t.matrix());
  EXPECT_TRUE(moved.objects[0].points.xyz[0].isApprox(Eigen::Vector3f(1, 3, 3), 1e-5F));
  EXPECT_TRUE(moved.objects[0].points.xyz[1].isApprox(Eigen::Vector3f(-1, 2, 3), 1e-5F));
  EXPECT_TRUE(moved.scan_cloud->points.xyz[0].isApprox(Eigen::Vector3f(1, 2, 4), 1e-5F));
  EXPECT_EQ(moved.relationships, g.relationships);
  EXPECT_EQ(moved.objects[0].label, "chair");
}

TEST(LoadBenchmarkScans, ReturnsTheScansOfASplitInListOrder) {
  const TinyBenchmark& bench = TinyBenchmark::Get();
  ASSERT_TRUE(bench.ok());
  auto ids = ReadIdList(bench.root() / "splits" / "test_scans.txt");
  ASSERT_TRUE(ids.ok());
  auto scans = LoadBenchmarkScans(bench.root(), "test");
  ASSERT_TRUE(scans.ok()) << scans.status().ToString();
  ASSERT_EQ(scans->size(), ids->size());
  for (std::size_t i = 0; i < ids->size(); ++i) EXPECT_EQ((*scans)[i].scene_id, (*ids)[i]);
}

TEST(LoadScanIndex, GroupsRescansUnderTheirReferenceWithRigidTransforms) {
  const TinyBenchmark& bench = TinyBenchmark::Get();
  ASSERT_TRUE(bench.ok());
  auto index = LoadScanIndex(bench.root());
  ASSERT_TRUE(index.ok()) << index.status().ToString();
  std::set<std::string> scans;
  int rescans = 0;
  for (const ScanIndexEntry& e : *index) {
    EXPECT_TRUE(e.split == "train" || e.split == "val" || e.split == "test") << e.split;
    EXPECT_FALSE(e.room_type.empty());
    scans.insert(e.reference_id);
    for (const RescanInfo& r : e.rescans) {
      ++rescans;
      scans.insert(r.scan_id);
      EXPECT_EQ(r.reference_id, e.reference_id);
      const Eigen::Matrix3f rot = r.to_reference.topLeftCorner<3, 3>();
      EXPECT_LT((rot.transpose() * rot - Eigen::Matrix3f::Identity()).norm(), 1e-4F);
      EXPECT_EQ(r.moved.size(), r.moved_transforms.size());
    }
  }
  EXPECT_GT(rescans, 0);
  std::size_t listed = 0;
  for (const char* split : {"train", "val", "test"}) {
    listed += ReadIdList(bench.root() / "splits" / (std::string(split) + "_scans.txt"))->size();
  }
  EXPECT_EQ(scans.size(), listed);
}

TEST(ReadIdList, SkipsBlankLinesAndLineEndings) {
  TempDir dir("sgalign-ids");
  ASSERT_TRUE(WriteFileAtomically(dir.path() / "ids.txt", "a\r\n\nb  \n\tc\n").ok());
  auto ids = ReadIdList(dir.path() / "ids.txt");
  ASSERT_TRUE(ids.ok());
  EXPECT_EQ(*ids, (std::vector<std::string>{"a", "b", "\tc"}));
  auto missing = ReadIdList(dir.path() / "none.txt");
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.status().code(), StatusCode::kNotFound);
}

TEST(ReadPairFile, ReadsPairsAndRejectsMalformedEntries) {
  TempDir dir("sgalign-pairs");
  const fs::path file = dir.path() / "pairs.json";
  ASSERT_TRUE(WriteFileAtomically(file, R"([{"src": "a_0", "ref": "a_1", "overlap": 0.25, "anchorIds": [3, 5]},
                                            {"src": "b_0", "ref": "c_0"}])").ok());
  auto pairs = ReadPairFile(file);
  ASSERT_TRUE(pairs.ok()) << pairs.status().ToString();
  ASSERT_EQ(pairs->size(), 2U);
  EXPECT_EQ((*pairs)[0].src_id, "a_0");
  EXPECT_DOUBLE_EQ((*pairs)[0].overlap, 0.25);
  EXPECT_EQ((*pairs)[0].anchor_ids, (std::vector<std::int32_t>{3, 5}));
  EXPECT_TRUE((*pairs)[1].anchor_ids.empty());
  for (const char* bad : {R"({"src": "a"})", R"([{"src": "a"}])", R"([{"src": 1, "ref": "b"}])",
                          R"([{"src": "a", "ref": "b", "overlap": 1.5}])",
                          R"([{"src": "a", "ref": "b", "overlap": "half"}])",
                          R"([{"src": "a", "ref": "b", "anchorIds": [1.5]}])",
                          R"([{"src": "a", "ref": "b", "anchorIds": [99999999999]}])", "[{", ""}) {
    ASSERT_TRUE(WriteFileAtomically(file, bad).ok());
    auto result = ReadPairFile(file);
    ASSERT_FALSE(result.ok()) << bad;
    EXPECT_EQ(result.status().code(), StatusCode::kInvalidArgument) << bad;
    EXPECT_NE(result.status().message().find("pairs.json"), std::string::npos) << result.status().message();
  }
}

}  // namespace
}  // namespace sgalign
