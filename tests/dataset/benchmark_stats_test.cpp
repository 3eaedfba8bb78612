// Benchmark statistics: the distribution summary, and the statistics of a generated tiny
// benchmark agreeing with what its files hold, in text and JSON.
#include "sgalign/dataset/benchmark_stats.h"

#include <numeric>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "sgalign/dataset/benchmark_dataset.h"
#include "tests/generator/generated_benchmark.h"

namespace sgalign {
namespace {

using ::testing::HasSubstr;
using testing::TinyBenchmark;

TEST(Summarize, GivesInterpolatedQuantilesOfAnyOrder) {
  const Distribution d = Summarize({10, 0, 5, 3, 7, 1, 2, 9, 4, 8, 6});
  EXPECT_EQ(d.count, 11U);
  EXPECT_DOUBLE_EQ(d.min, 0);
  EXPECT_DOUBLE_EQ(d.max, 10);
  EXPECT_DOUBLE_EQ(d.median, 5);
  EXPECT_DOUBLE_EQ(d.p10, 1);
  EXPECT_DOUBLE_EQ(d.p90, 9);
  EXPECT_DOUBLE_EQ(d.mean, 5);
  EXPECT_DOUBLE_EQ(Summarize({1, 2}).median, 1.5);
  EXPECT_EQ(Summarize({}).count, 0U);
}

TEST(BenchmarkStats, AgreeWithTheFilesOfAGeneratedBenchmark) {
  const TinyBenchmark& bench = TinyBenchmark::Get();
  ASSERT_TRUE(bench.ok());
  auto stats = ComputeBenchmarkStats(bench.root());
  ASSERT_TRUE(stats.ok()) << stats.status().ToString();
  EXPECT_EQ(stats->preset, "tiny");
  EXPECT_EQ(stats->seed, std::to_string(testing::kTinySeed));
  std::size_t scans = 0, subscenes = 0, pairs = 0;
  for (const char* split : {"train", "val", "test"}) {
    const auto& c = bench.summary().splits.at(split);
    const SplitStats& s = stats->splits.at(split);
    EXPECT_EQ(static_cast<int>(s.scans), c.scans);
    EXPECT_EQ(static_cast<int>(s.subscenes), c.subscenes);
    EXPECT_EQ(static_cast<int>(s.pairs), c.pairs);
    EXPECT_EQ(static_cast<int>(s.non_overlapping_pairs), c.non_overlapping_pairs);
    scans += s.scans;
    subscenes += s.subscenes;
    pairs += s.pairs;
  }
  EXPECT_EQ(stats->objects_per_scan.count, scans);
  EXPECT_EQ(stats->points_per_subscene.count, subscenes);
  EXPECT_EQ(stats->anchors_per_pair.count, pairs);
  EXPECT_EQ(std::accumulate(stats->overlap_histogram.begin(), stats->overlap_histogram.end(), std::size_t{0}), pairs);
  EXPECT_EQ(stats->overlap_histogram[0], 0U) << "no pair below 0.1 overlap";
  EXPECT_EQ(stats->overlap_histogram[9], 0U) << "no pair above 0.9 overlap";
  double labels = 0, predicates = 0;
  for (const auto& [k, v] : stats->label_shares) labels += v;
  for (const auto& [k, v] : stats->predicate_shares) predicates += v;
  EXPECT_NEAR(labels, 1.0, 1e-9);
  EXPECT_NEAR(predicates, 1.0, 1e-9);
  EXPECT_GT(stats->label_shares.at("wall"), 0.05);
  EXPECT_GT(stats->lookalike_fraction, 0.0);
  EXPECT_GE(stats->objects_per_scan.min, 10);
  EXPECT_GT(stats->attribute_words_per_object, 1.0);
}

TEST(BenchmarkStats, PrintTheRealFiguresNextToTheGeneratedOnesAsTextAndJson) {
  const TinyBenchmark& bench = TinyBenchmark::Get();
  ASSERT_TRUE(bench.ok());
  auto stats = ComputeBenchmarkStats(bench.root());
  ASSERT_TRUE(stats.ok());
  const std::string text = FormatBenchmarkStats(*stats);
  EXPECT_THAT(text, HasSubstr("preset tiny, seed 11"));
  EXPECT_THAT(text, HasSubstr("1335 scans"));
  EXPECT_THAT(text, HasSubstr("6731 train / 843 test sub-scenes"));
  EXPECT_THAT(text, HasSubstr("| wall |"));
  EXPECT_THAT(text, HasSubstr("| same color |"));
  EXPECT_THAT(text, HasSubstr("overlap histogram"));
  const auto json = nlohmann::json::parse(BenchmarkStatsJson(*stats));
  EXPECT_EQ(json["preset"], "tiny");
  EXPECT_EQ(json["splits"]["test"]["scans"], stats->splits.at("test").scans);
  EXPECT_EQ(json["real_3rscan"]["paper"]["train_pairs"], 15102);
  EXPECT_EQ(json["pairs"]["overlap_histogram"].size(), 10U);
  EXPECT_DOUBLE_EQ(json["scans"]["objects_per_scan"]["median"].get<double>(), stats->objects_per_scan.median);
}

TEST(BenchmarkStats, AFolderWithoutABenchmarkIsAnError) {
  testing::TempDir empty("sgalign-no-bench");
  auto stats = ComputeBenchmarkStats(empty.path());
  ASSERT_FALSE(stats.ok());
  EXPECT_EQ(stats.status().code(), StatusCode::kNotFound);
}

}  // namespace
}  // namespace sgalign
