// Statistics of a benchmark, computed by reading its files back through the loaders
// (LoadBenchmarkScans, LoadBenchmarkSplit), printed next to the real 3RScan/3DSSG figures of
// benchmark.md: scans, sub-scenes and pairs per split, objects per scan and per sub-scene,
// points per sub-scene and per object, sub-scene extent, overlap histogram, relationships per
// object, predicate shares, label shares, attribute words per object, and look-alike objects
// (same label and same attribute words in one scan, the duplicates the paper fails on); and the
// realism table (realism_stats.h), each row next to real 3RScan's figure and its tolerance. The
// pair rows are measured on at most kRealismPairsPerSplit pairs of each split, evenly spaced in
// the split's pair list.
//
// Splits are loaded one at a time to bound memory.
// Failure: the loaders' Status. Thread-safety: no shared state.
#pragma once

#include <cstddef>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "sgalign/core/status.h"
#include "sgalign/dataset/realism_stats.h"

namespace sgalign {

inline constexpr std::size_t kRealismPairsPerSplit = 150;

struct Distribution {
  std::size_t count = 0;
  double mean = 0, min = 0, p10 = 0, median = 0, p90 = 0, max = 0;
};
Distribution Summarize(std::vector<double> values);

struct SplitStats {
  std::size_t scans = 0;
  std::size_t subscenes = 0;
  std::size_t pairs = 0;
  std::size_t non_overlapping_pairs = 0;
};

struct BenchmarkStats {
  std::string preset;
  std::string seed;
  std::map<std::string, SplitStats> splits;

  // Whole scans (3DSSG files).
  Distribution objects_per_scan;
  Distribution points_per_scan;
  double relationships_per_object = 0;   // all relationships / all objects
  Distribution relationships_per_scan;
  std::map<std::string, double> predicate_shares;
  std::map<std::string, double> label_shares;
  double attribute_words_per_object = 0;
  std::map<std::string, double> attribute_kind_shares;  // of all words
  double lookalike_fraction = 0;  // objects with a look-alike in their scan

  // Sub-scenes (all splits).
  Distribution objects_per_subscene;
  Distribution present_objects_per_subscene;  // >= 50 points
  Distribution points_per_subscene;
  Distribution points_per_object;             // pooled over all sub-scene objects
  Distribution subscene_median_points;        // per sub-scene: median points per object
  Distribution subscene_min_points;
  Distribution subscene_max_points;
  Distribution subscene_extent;               // m, larger horizontal side of the bounding box
  double subscene_relationships_per_object = 0;

  // Pairs (all splits).
  std::vector<std::size_t> overlap_histogram;  // 10 bins of 0.1
  Distribution anchors_per_pair;

  std::vector<RealismRow> realism;
  bool RealismInside() const;  // every row inside its tolerance
};

StatusOr<BenchmarkStats> ComputeBenchmarkStats(const std::filesystem::path& root);

// Markdown-ish text with the real 3RScan/3DSSG figures next to the generated ones.
std::string FormatBenchmarkStats(const BenchmarkStats& stats);
// The same as a JSON document (generated values and the real reference values).
std::string BenchmarkStatsJson(const BenchmarkStats& stats);

}  // namespace sgalign
