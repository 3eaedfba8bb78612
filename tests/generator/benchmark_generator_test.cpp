// The generated benchmark as a whole (tiny preset): determinism, the documented layout, the
// files read back through the project's loaders, and rescans with their recorded changes.
#include "sgalign/generator/benchmark_generator.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "sgalign/core/predicates.h"
#include "sgalign/core/validation.h"
#include "sgalign/dataset/benchmark_dataset.h"
#include "sgalign/io/file_io.h"
#include "sgalign/io/load_any.h"
#include "sgalign/io/npy.h"
#include "sgalign/io/rscan.h"
#include "tests/generator/generated_benchmark.h"

namespace sgalign::generator {
namespace {

namespace fs = std::filesystem;
using sgalign::testing::TempDir;
using sgalign::testing::TinyBenchmark;

std::uint64_t Fnv1a(const std::string& bytes) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 0x100000001b3ULL;
  }
  return h;
}

// Relative path -> (size, FNV-1a hash) of every regular file under root.
std::map<std::string, std::pair<std::size_t, std::uint64_t>> HashTree(const fs::path& root) {
  std::map<std::string, std::pair<std::size_t, std::uint64_t>> out;
  for (const auto& entry : fs::recursive_directory_iterator(root)) {
    if (!entry.is_regular_file()) continue;
    auto bytes = ReadFileBytes(entry.path());
    EXPECT_TRUE(bytes.ok()) << bytes.status().ToString();
    if (!bytes.ok()) continue;
    out[fs::relative(entry.path(), root).generic_string()] = {bytes->size(), Fnv1a(*bytes)};
  }
  return out;
}

nlohmann::json ReadJsonFile(const fs::path& file) {
  auto text = ReadFileBytes(file);
  EXPECT_TRUE(text.ok()) << text.status().ToString();
  return text.ok() ? nlohmann::json::parse(*text) : nlohmann::json();
}

std::vector<std::string> Ids(const fs::path& file) {
  auto ids = ReadIdList(file);
  EXPECT_TRUE(ids.ok()) << ids.status().ToString();
  return ids.ok() ? *ids : std::vector<std::string>{};
}

TEST(BenchmarkGenerator, SameSeedGivesByteIdenticalFilesWhateverTheThreadCount) {
  const TinyBenchmark& a = TinyBenchmark::Get();
  ASSERT_TRUE(a.ok());
  TempDir other("sgalign-tiny-again");
  auto config = PresetConfig("tiny", testing::kTinySeed);
  ASSERT_TRUE(config.ok());
  config->threads = 1;  // the shared one used 2
  config->overwrite = true;
  auto summary = GenerateBenchmark(*config, other.path());
  ASSERT_TRUE(summary.ok()) << summary.status().ToString();
  for (const char* split : {"train", "val", "test"}) {
    const SplitCounts& fresh = summary->splits.at(split);
    const SplitCounts& manifest = a.summary().splits.at(split);  // read from manifest.json
    EXPECT_EQ(fresh.scans, manifest.scans);
    EXPECT_EQ(fresh.subscenes, manifest.subscenes);
    EXPECT_EQ(fresh.pairs, manifest.pairs);
    EXPECT_EQ(fresh.non_overlapping_pairs, manifest.non_overlapping_pairs);
  }
  const auto first = HashTree(a.root());
  const auto second = HashTree(other.path());
  EXPECT_GT(first.size(), 50U);
  ASSERT_EQ(first.size(), second.size());
  for (const auto& [path, hash] : first) {
    auto it = second.find(path);
    ASSERT_NE(it, second.end()) << path << " missing from the second run";
    EXPECT_EQ(hash, it->second) << path << " differs between two runs with the same seed";
  }
}

TEST(BenchmarkGenerator, DifferentSeedsGiveDifferentBenchmarks) {
  const TinyBenchmark& a = TinyBenchmark::Get();
  const TinyBenchmark& b = TinyBenchmark::Get(testing::kTinySeed + 1);
  ASSERT_TRUE(a.ok() && b.ok());
  const auto scans_a = Ids(a.root() / "splits" / "train_scans.txt");
  const auto scans_b = Ids(b.root() / "splits" / "train_scans.txt");
  ASSERT_FALSE(scans_a.empty());
  std::vector<std::string> common;
  std::set_intersection(scans_a.begin(), scans_a.end(), scans_b.begin(), scans_b.end(),
                        std::back_inserter(common));
  EXPECT_TRUE(common.empty()) << "scan ids are drawn from the seed";
  auto objects_a = ReadFileBytes(a.root() / "3DSSG" / "objects.json");
  auto objects_b = ReadFileBytes(b.root() / "3DSSG" / "objects.json");
  ASSERT_TRUE(objects_a.ok() && objects_b.ok());
  EXPECT_NE(*objects_a, *objects_b);
}

TEST(BenchmarkGenerator, RefusesANonEmptyFolderUnlessToldToOverwrite) {
  TempDir dir("sgalign-nonempty");
  ASSERT_TRUE(WriteFileAtomically(dir.path() / "keep.txt", "x").ok());
  auto config = PresetConfig("tiny", 1);
  ASSERT_TRUE(config.ok());
  config->overwrite = false;
  auto result = GenerateBenchmark(*config, dir.path());
  ASSERT_FALSE(result.ok());
  EXPECT_EQ(result.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_TRUE(fs::exists(dir.path() / "keep.txt"));
}

TEST(BenchmarkGenerator, UnknownPresetIsInvalidArgument) {
  auto config = PresetConfig("huge", 1);
  ASSERT_FALSE(config.ok());
  EXPECT_EQ(config.status().code(), StatusCode::kInvalidArgument);
  for (const char* preset : {"tiny", "small", "full"}) EXPECT_TRUE(PresetConfig(preset, 1).ok()) << preset;
  auto full = PresetConfig("full", 1);
  EXPECT_EQ(full->train_rooms + full->val_rooms + full->test_rooms, 464);
  auto small = PresetConfig("small", 1);
  EXPECT_GE(small->test_rooms, 24) << "a test figure must not move by 0.01 between seeds";
  EXPECT_GE(small->val_rooms, 12);
}

TEST(BenchmarkGenerator, WritesEveryFileOfTheDocumentedLayout) {
  const TinyBenchmark& bench = TinyBenchmark::Get();
  ASSERT_TRUE(bench.ok());
  const fs::path root = bench.root();
  for (const char* file :
       {"manifest.json", "3RScan/3RScan.json", "3DSSG/objects.json", "3DSSG/relationships.json",
        "3DSSG/relationships.txt", "subscenes/objects.json", "subscenes/relationships.json",
        "subscenes/moved_transforms.json", "subscenes/predicted/objects.json",
        "subscenes/predicted/relationships.json", "subscenes/predicted/anchors_test.json",
        "subscenes/nonoverlapping_val.json", "subscenes/nonoverlapping_test.json"}) {
    EXPECT_TRUE(fs::is_regular_file(root / file)) << file;
  }
  for (const char* split : {"train", "val", "test"}) {
    const std::string s = split;
    for (const fs::path& file :
         {fs::path("splits") / (s + "_scans.txt"), fs::path("3DSSG") / ("objects_" + s + ".json"),
          fs::path("3DSSG") / ("relationships_" + s + ".json"),
          fs::path("subscenes") / (s + "_subscenes.txt"),
          fs::path("subscenes") / ("objects_" + s + ".json"),
          fs::path("subscenes") / ("relationships_" + s + ".json"),
          fs::path("subscenes") / ("anchors_" + s + ".json")}) {
      EXPECT_TRUE(fs::is_regular_file(root / file)) << file;
    }
    for (const std::string& scan : Ids(root / "splits" / (s + "_scans.txt"))) {
      EXPECT_TRUE(fs::is_regular_file(root / "3RScan" / scan / std::string(kRScanLabelledMeshFile))) << scan;
      EXPECT_TRUE(fs::is_regular_file(root / "3RScan" / scan / "trajectory.txt")) << scan;
    }
    for (const std::string& sub : Ids(root / "subscenes" / (s + "_subscenes.txt"))) {
      EXPECT_TRUE(fs::is_regular_file(root / "subscenes" / "scenes" / sub / "data.npy")) << sub;
    }
  }
  for (const char* set : {"rel_removed", "obj_removed", "rel_obj_removed", "wrong_labels", "wrong_labels_rels"}) {
    EXPECT_TRUE(fs::is_regular_file(root / "subscenes" / "noise" / set / "objects.json")) << set;
    EXPECT_TRUE(fs::is_regular_file(root / "subscenes" / "noise" / set / "relationships.json")) << set;
  }
  // The predicate list: the 41 3DSSG predicates in index order.
  auto list = ReadIdList(root / "3DSSG" / "relationships.txt");
  ASSERT_TRUE(list.ok());
  ASSERT_EQ(list->size(), static_cast<std::size_t>(kNumPredicates));
  for (int i = 0; i < kNumPredicates; ++i) EXPECT_EQ((*list)[static_cast<std::size_t>(i)], kPredicates[static_cast<std::size_t>(i)]);
}

TEST(BenchmarkGenerator, ManifestCountsTheFilesOnDisk) {
  const TinyBenchmark& bench = TinyBenchmark::Get();
  ASSERT_TRUE(bench.ok());
  const nlohmann::json manifest = ReadJsonFile(bench.root() / "manifest.json");
  EXPECT_EQ(manifest["preset"], "tiny");
  EXPECT_EQ(manifest["seed"], testing::kTinySeed);
  auto config = PresetConfig("tiny", 1);
  const std::map<std::string, int> rooms = {
      {"train", config->train_rooms}, {"val", config->val_rooms}, {"test", config->test_rooms}};
  for (const char* split : {"train", "val", "test"}) {
    const std::string s = split;
    const auto& m = manifest["splits"][s];
    EXPECT_EQ(m["rooms"], rooms.at(s)) << s;
    EXPECT_GE(m["scans"].get<int>(), m["rooms"].get<int>()) << s;
    EXPECT_EQ(m["scans"], Ids(bench.root() / "splits" / (s + "_scans.txt")).size()) << s;
    EXPECT_EQ(m["subscenes"], Ids(bench.root() / "subscenes" / (s + "_subscenes.txt")).size()) << s;
    EXPECT_EQ(m["pairs"], ReadJsonFile(bench.root() / "subscenes" / ("anchors_" + s + ".json")).size()) << s;
    EXPECT_GT(m["subscenes"].get<int>(), 0) << s;
    EXPECT_GT(m["pairs"].get<int>(), 0) << s;
  }
}

TEST(BenchmarkGenerator, ScansLoadThroughThe3RScanLoaderAndValidate) {
  const TinyBenchmark& bench = TinyBenchmark::Get();
  ASSERT_TRUE(bench.ok());
  const fs::path root = bench.root();
  auto scans = LoadRScanRoot(root / "3DSSG" / "objects.json", root / "3DSSG" / "relationships.json",
                             root / "3RScan");
  ASSERT_TRUE(scans.ok()) << scans.status().ToString();
  std::size_t listed = 0;
  for (const char* split : {"train", "val", "test"}) listed += Ids(root / "splits" / (std::string(split) + "_scans.txt")).size();
  ASSERT_EQ(scans->size(), listed);
  for (const SceneGraph& g : *scans) {
    EXPECT_TRUE(ValidateSceneGraph(g).ok()) << ValidateSceneGraph(g).ToString();
    EXPECT_GE(g.objects.size(), 10U) << g.scene_id;
    EXPECT_LE(g.objects.size(), 64U) << g.scene_id;
    EXPECT_FALSE(g.relationships.empty()) << g.scene_id;
    ASSERT_TRUE(g.scan_cloud.has_value());
    EXPECT_TRUE(g.scan_cloud->points.has_color());
  }
  // The generic entry point reads a scan's labelled PLY on its own.
  const std::string first = scans->front().scene_id;
  auto ply = LoadAnyInput(root / "3RScan" / first / std::string(kRScanLabelledMeshFile));
  ASSERT_TRUE(ply.ok()) << ply.status().ToString();
  EXPECT_EQ(ply->format, kFormatLabelledPly);
  ASSERT_EQ(ply->scenes.size(), 1U);
  EXPECT_EQ(ply->scenes[0].scene_id, first);
  EXPECT_EQ(ply->scenes[0].scan_cloud->points.size(), scans->front().scan_cloud->points.size());
}

TEST(BenchmarkGenerator, SubscenesLoadThroughTheDataNpyReaderAndValidate) {
  const TinyBenchmark& bench = TinyBenchmark::Get();
  ASSERT_TRUE(bench.ok());
  const fs::path sub = bench.root() / "subscenes";
  auto graphs = LoadRScanScenes(sub / "objects.json", sub / "relationships.json",
                                [&](const std::string& id) { return sub / "scenes" / id / "data.npy"; });
  ASSERT_TRUE(graphs.ok()) << graphs.status().ToString();
  std::size_t listed = 0;
  for (const char* split : {"train", "val", "test"}) listed += Ids(sub / (std::string(split) + "_subscenes.txt")).size();
  ASSERT_EQ(graphs->size(), listed);
  for (const SceneGraph& g : *graphs) {
    EXPECT_TRUE(ValidateSceneGraph(g).ok()) << ValidateSceneGraph(g).ToString();
    auto npy = ReadSubscanNpy(sub / "scenes" / g.scene_id / "data.npy");
    ASSERT_TRUE(npy.ok()) << npy.status().ToString();
    EXPECT_EQ(npy->size(), g.scan_cloud->points.size());
    EXPECT_EQ(npy->object_id.size(), npy->size());
    EXPECT_EQ(npy->global_id.size(), npy->size());
    EXPECT_EQ(npy->rio27.size(), npy->size());
    EXPECT_TRUE(npy->points.has_color());
    // Every object's points come from the cloud, with its id.
    std::size_t labelled = 0;
    for (const SceneObject& o : g.objects) labelled += o.points.size();
    EXPECT_LE(labelled, npy->size());
    EXPECT_GT(labelled, 0U);
  }
  // The generic entry point: one data.npy, and the sub-scene objects.json with its clouds
  // found under scenes/.
  auto any = LoadAnyInput(sub / "scenes" / graphs->front().scene_id / "data.npy");
  ASSERT_TRUE(any.ok()) << any.status().ToString();
  EXPECT_EQ(any->format, kFormatSubscanNpy);
  ASSERT_EQ(any->scenes.size(), 1U);
  EXPECT_EQ(any->scenes[0].scan_cloud->points.size(), graphs->front().scan_cloud->points.size());
  auto all = LoadAnyInput(sub / "objects.json");
  ASSERT_TRUE(all.ok()) << all.status().ToString();
  EXPECT_EQ(all->format, kFormatRScan);
  EXPECT_EQ(all->scenes.size(), listed);
}

TEST(BenchmarkGenerator, TrajectoriesHaveRigidPosesAndTheCameraIntrinsics) {
  const TinyBenchmark& bench = TinyBenchmark::Get();
  ASSERT_TRUE(bench.ok());
  const std::string scan = Ids(bench.root() / "splits" / "train_scans.txt").front();
  auto text = ReadFileBytes(bench.root() / "3RScan" / scan / "trajectory.txt");
  ASSERT_TRUE(text.ok());
  EXPECT_THAT(*text, ::testing::HasSubstr("# intrinsics: width 160 height 120"));
  std::istringstream in(*text);
  std::string line;
  int frames = 0;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream row(line);
    int index = -1;
    row >> index;
    EXPECT_EQ(index, frames);
    Eigen::Matrix4d m;
    for (int k = 0; k < 16; ++k) row >> m(k / 4, k % 4);
    ASSERT_FALSE(row.fail()) << line;
    const Eigen::Matrix3d r = m.topLeftCorner<3, 3>();
    EXPECT_LT((r.transpose() * r - Eigen::Matrix3d::Identity()).norm(), 1e-4);
    EXPECT_NEAR(m(3, 3), 1.0, 1e-9);
    ++frames;
  }
  EXPECT_GE(frames, 90);
}

// Rescans: the recorded transform maps each rescan onto its reference scan, and the recorded
// changes agree with the objects of the two scans.
TEST(BenchmarkGenerator, RescansRecordTheirTransformAndChanges) {
  const TinyBenchmark& bench = TinyBenchmark::Get();
  ASSERT_TRUE(bench.ok());
  auto index = LoadScanIndex(bench.root());
  ASSERT_TRUE(index.ok()) << index.status().ToString();
  auto scans = LoadRScanRoot(bench.root() / "3DSSG" / "objects.json",
                             bench.root() / "3DSSG" / "relationships.json", bench.root() / "3RScan");
  ASSERT_TRUE(scans.ok());
  std::map<std::string, const SceneGraph*> by_id;
  for (const SceneGraph& g : *scans) by_id[g.scene_id] = &g;
  auto centroid = [](const SceneObject& o) {
    Eigen::Vector3f c = Eigen::Vector3f::Zero();
    for (const auto& p : o.points.xyz) c += p;
    return c / static_cast<float>(o.points.size());
  };
  int rescans = 0;
  std::vector<float> still_errors, moved_errors;
  for (const ScanIndexEntry& entry : *index) {
    ASSERT_TRUE(by_id.count(entry.reference_id));
    const SceneGraph& ref = *by_id[entry.reference_id];
    for (const RescanInfo& r : entry.rescans) {
      ++rescans;
      ASSERT_TRUE(by_id.count(r.scan_id));
      const SceneGraph& scan = *by_id[r.scan_id];
      const Eigen::Matrix3f rot = r.to_reference.topLeftCorner<3, 3>();
      EXPECT_LT((rot.transpose() * rot - Eigen::Matrix3f::Identity()).norm(), 1e-4F);
      for (std::int32_t id : r.removed) {
        EXPECT_NE(ref.FindObject(id), nullptr) << "removed object " << id << " was in the reference";
        EXPECT_EQ(scan.FindObject(id), nullptr) << "removed object " << id << " is still in the rescan";
      }
      for (std::int32_t id : r.added) {
        EXPECT_EQ(ref.FindObject(id), nullptr) << "added object " << id << " was already there";
        EXPECT_NE(scan.FindObject(id), nullptr) << "added object " << id << " is not in the rescan";
      }
      std::set<std::int32_t> changed(r.moved.begin(), r.moved.end());
      changed.insert(r.relabelled.begin(), r.relabelled.end());
      for (std::int32_t id : r.relabelled) {
        ASSERT_NE(ref.FindObject(id), nullptr);
        ASSERT_NE(scan.FindObject(id), nullptr);
        EXPECT_NE(ref.FindObject(id)->label, scan.FindObject(id)->label);
      }
      for (const SceneObject& o : scan.objects) {
        const SceneObject* before = ref.FindObject(o.id);
        if (before == nullptr || o.points.size() < 200 || before->points.size() < 200) continue;
        const Eigen::Vector3f now = (r.to_reference * centroid(o).homogeneous()).head<3>();
        if (!changed.count(o.id)) {
          EXPECT_EQ(before->label, o.label);
          still_errors.push_back((now - centroid(*before)).norm());
        } else if (r.moved_transforms.count(o.id)) {
          const Eigen::Vector3f expected = (r.moved_transforms.at(o.id) * centroid(*before).homogeneous()).head<3>();
          moved_errors.push_back((now - expected).norm());
        }
      }
    }
  }
  EXPECT_GT(rescans, 0) << "the tiny preset has rescans";
  ASSERT_GT(still_errors.size(), 20U);
  ASSERT_FALSE(moved_errors.empty());
  auto median = [](std::vector<float> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  // Centroids of resampled, partly occluded surfaces move a little; a wrong transform moves
  // them by metres (scan frames differ by up to 3 m and any rotation).
  EXPECT_LT(median(still_errors), 0.05F);
  EXPECT_LT(median(moved_errors), 0.10F);
}

}  // namespace
}  // namespace sgalign::generator
