// The "hard" difficulty: it changes the benchmark the way it says (identical copies, plain
// clutter, partial objects, sparser points and words), stays valid for the loaders, and is as
// deterministic as the standard one; the standard one does not record a difficulty.
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "sgalign/core/validation.h"
#include "sgalign/generator/benchmark_generator.h"
#include "sgalign/generator/catalogue.h"
#include "sgalign/io/file_io.h"
#include "sgalign/io/rscan.h"
#include "tests/generator/generated_benchmark.h"

namespace sgalign::generator {
namespace {

namespace fs = std::filesystem;
using sgalign::testing::TempDir;
using sgalign::testing::TinyBenchmark;

std::map<std::string, std::string> ReadTree(const fs::path& root) {
  std::map<std::string, std::string> out;
  for (const auto& entry : fs::recursive_directory_iterator(root)) {
    if (!entry.is_regular_file()) continue;
    auto bytes = ReadFileBytes(entry.path());
    EXPECT_TRUE(bytes.ok()) << bytes.status().ToString();
    if (bytes.ok()) out[fs::relative(entry.path(), root).generic_string()] = std::move(*bytes);
  }
  return out;
}

BenchmarkConfig HardTiny(int threads) {
  auto config = PresetConfig("tiny", testing::kTinySeed);
  EXPECT_TRUE(config.ok());
  EXPECT_TRUE(ApplyDifficulty(*config, "hard").ok());
  config->threads = threads;
  config->overwrite = true;
  return *config;
}

TEST(Difficulty, UnknownNameIsInvalidArgumentAndStandardChangesNothing) {
  auto config = PresetConfig("small", 1);
  ASSERT_TRUE(config.ok());
  const Status bad = ApplyDifficulty(*config, "extreme");
  EXPECT_EQ(bad.code(), StatusCode::kInvalidArgument);
  BenchmarkConfig standard = *config;
  ASSERT_TRUE(ApplyDifficulty(standard, "standard").ok());
  EXPECT_EQ(standard.difficulty, "standard");
  EXPECT_EQ(standard.layout.duplicate_set_probability, 0.0);
  EXPECT_EQ(standard.subscenes.partial_object_probability, 0.0);
  EXPECT_EQ(standard.sampling.attribute_drop, 0.0);
  BenchmarkConfig hard = *config;
  ASSERT_TRUE(ApplyDifficulty(hard, "hard").ok());
  EXPECT_EQ(hard.difficulty, "hard");
  EXPECT_GT(hard.layout.duplicate_set_probability, 0.0);
  EXPECT_GT(hard.subscenes.partial_object_probability, 0.0);
  EXPECT_LT(hard.subscenes.max_fraction, config->subscenes.max_fraction);
  EXPECT_GT(hard.sampling.position_noise, config->sampling.position_noise);
}

TEST(Difficulty, HardTinyIsDeterministicDiffersFromStandardAndRecordsItself) {
  TempDir a("sgalign-hard-a"), b("sgalign-hard-b");
  ASSERT_TRUE(GenerateBenchmark(HardTiny(2), a.path()).ok());
  ASSERT_TRUE(GenerateBenchmark(HardTiny(1), b.path()).ok());
  const auto first = ReadTree(a.path());
  const auto second = ReadTree(b.path());
  EXPECT_GT(first.size(), 50U);
  ASSERT_EQ(first.size(), second.size());
  for (const auto& [path, bytes] : first) {
    auto it = second.find(path);
    ASSERT_NE(it, second.end()) << path;
    EXPECT_TRUE(bytes == it->second) << path << " differs between two hard runs with the same seed";
  }
  const auto hard_manifest = nlohmann::json::parse(first.at("manifest.json"));
  EXPECT_EQ(hard_manifest.value("difficulty", ""), "hard");

  const TinyBenchmark& standard = TinyBenchmark::Get();
  ASSERT_TRUE(standard.ok());
  const auto standard_tree = ReadTree(standard.root());
  const auto standard_manifest = nlohmann::json::parse(standard_tree.at("manifest.json"));
  EXPECT_FALSE(standard_manifest.contains("difficulty")) << "the standard manifest stays as it was";
  for (const char* file : {"3DSSG/objects.json", "subscenes/objects.json", "subscenes/anchors_train.json"}) {
    ASSERT_TRUE(standard_tree.count(file) && first.count(file)) << file;
    EXPECT_FALSE(standard_tree.at(file) == first.at(file)) << file << " is the same in hard and standard";
  }
}

TEST(Difficulty, HardTinyLoadsAndValidates) {
  TempDir dir("sgalign-hard-load");
  ASSERT_TRUE(GenerateBenchmark(HardTiny(2), dir.path()).ok());
  const fs::path root = dir.path();
  auto scans = LoadRScanRoot(root / "3DSSG" / "objects.json", root / "3DSSG" / "relationships.json",
                             root / "3RScan");
  ASSERT_TRUE(scans.ok()) << scans.status().ToString();
  EXPECT_EQ(scans->size(), 10U);
  for (const SceneGraph& g : *scans) EXPECT_TRUE(ValidateSceneGraph(g).ok()) << ValidateSceneGraph(g).ToString();
  const fs::path sub = root / "subscenes";
  auto graphs = LoadRScanScenes(sub / "objects.json", sub / "relationships.json",
                                [&](const std::string& id) { return sub / "scenes" / id / "data.npy"; });
  ASSERT_TRUE(graphs.ok()) << graphs.status().ToString();
  EXPECT_GT(graphs->size(), 10U);
  for (const SceneGraph& g : *graphs) EXPECT_TRUE(ValidateSceneGraph(g).ok()) << ValidateSceneGraph(g).ToString();
  // A noise set (clouds of the ground-truth sub-scenes) and the predicted set (its own clouds).
  auto noisy = LoadRScanScenes(sub / "noise" / "wrong_labels" / "objects.json",
                               sub / "noise" / "wrong_labels" / "relationships.json",
                               [&](const std::string& id) { return sub / "scenes" / id / "data.npy"; });
  EXPECT_TRUE(noisy.ok()) << noisy.status().ToString();
  auto predicted = LoadRScanScenes(sub / "predicted" / "objects.json", sub / "predicted" / "relationships.json",
                                   [&](const std::string& id) { return sub / "predicted" / "scenes" / id / "data.npy"; });
  EXPECT_TRUE(predicted.ok()) << predicted.status().ToString();
}

// Share of non-structural objects that share their design with another object of the room.
double CopyShare(const LayoutParams& params, int rooms) {
  int copies = 0, total = 0;
  for (int seed = 0; seed < rooms; ++seed) {
    Rng rng(static_cast<std::uint64_t>(seed) + 1000);
    const Room room = GenerateRoom(DrawRoomType(rng), params, rng);
    std::map<const ObjectDesign*, int> uses;
    for (const PlacedObject& o : room.objects) {
      if (!IsStructural(o.label)) ++uses[o.design.get()];
    }
    for (const auto& [design, n] : uses) {
      total += n;
      if (n >= 2) copies += n;
    }
  }
  return total > 0 ? static_cast<double>(copies) / total : 0.0;
}

TEST(Difficulty, HardRoomsHaveMoreIdenticalCopies) {
  BenchmarkConfig hard;
  ASSERT_TRUE(ApplyDifficulty(hard, "hard").ok());
  const double standard_share = CopyShare(LayoutParams{}, 150);
  const double hard_share = CopyShare(hard.layout, 150);
  std::printf("objects sharing their design with another in the room (150 rooms): standard %.3f, hard %.3f\n",
              standard_share, hard_share);
  EXPECT_GT(hard_share, standard_share + 0.05);
}

TEST(Difficulty, PartialObjectsKeepOneSideOfTheirPoints) {
  // Two objects of 1000 points on a line each; every object cut with probability 1.
  std::vector<Eigen::Vector3f> points;
  std::vector<std::int32_t> owner;
  for (int i = 0; i < 2000; ++i) {
    points.emplace_back(0.001F * static_cast<float>(i % 1000), 0.002F * static_cast<float>(i % 1000), 0.0F);
    owner.push_back(i < 1000 ? 5 : 9);
  }
  SubsceneCut cut;
  for (std::uint32_t i = 0; i < 2000; ++i) cut.points.push_back(i);
  SubsceneParams params;
  Rng rng(3);
  SubsceneCut unchanged = cut;
  MakeObjectsPartial(unchanged, points, owner, params, rng);  // probability 0: nothing happens
  EXPECT_EQ(unchanged.points.size(), 2000U);
  params.partial_object_probability = 1.0;
  MakeObjectsPartial(cut, points, owner, params, rng);
  EXPECT_TRUE(std::is_sorted(cut.points.begin(), cut.points.end()));
  const auto kept5 = std::count_if(cut.points.begin(), cut.points.end(), [&](std::uint32_t i) { return owner[i] == 5; });
  const auto kept9 = static_cast<std::ptrdiff_t>(cut.points.size()) - kept5;
  for (const auto kept : {kept5, kept9}) {
    EXPECT_GE(kept, 240);
    EXPECT_LE(kept, 760);
  }
}

TEST(Difficulty, HardScansHaveFewerPointsOnSmallObjectsAndFewerWords) {
  BenchmarkConfig hard;
  ASSERT_TRUE(ApplyDifficulty(hard, "hard").ok());
  std::size_t small_standard = 0, small_hard = 0, words_standard = 0, words_hard = 0;
  for (std::uint64_t seed = 0; seed < 6; ++seed) {
    Rng layout_rng(seed);
    const Room room = GenerateRoom(DrawRoomType(layout_rng), LayoutParams{}, layout_rng);
    std::map<std::int32_t, bool> small;
    for (const PlacedObject& o : room.objects) small[o.id] = o.design->small;
    Rng a(seed + 50), b(seed + 50);
    const SceneGraph s = SampleScan("s", room, Eigen::Isometry3f::Identity(), {}, ScanSamplingParams{}, a);
    const SceneGraph h = SampleScan("h", room, Eigen::Isometry3f::Identity(), {}, hard.sampling, b);
    for (const SceneObject& o : s.objects) {
      if (small[o.id]) small_standard += o.points.size();
      for (const auto& [kind, words] : o.attributes) words_standard += words.size();
    }
    for (const SceneObject& o : h.objects) {
      if (small[o.id]) small_hard += o.points.size();
      for (const auto& [kind, words] : o.attributes) words_hard += words.size();
    }
  }
  EXPECT_LT(static_cast<double>(small_hard), 0.75 * static_cast<double>(small_standard));
  EXPECT_LT(static_cast<double>(words_hard), 0.8 * static_cast<double>(words_standard));
  EXPECT_GT(words_hard, 0U);
}

}  // namespace
}  // namespace sgalign::generator
