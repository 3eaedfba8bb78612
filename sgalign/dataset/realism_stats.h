// How much a benchmark looks like real 3RScan where it matters to matching and registration: the
// rows of `sgalign stats`' "realism" table, each next to the figure measured on real 3RScan
// sub-scans and 3DSSG annotations and the tolerance a generated benchmark must meet.
//
// The measurements are small functions of point clouds and scene graphs, so that each can be
// checked on a hand-made input; ComputeBenchmarkStats (benchmark_stats.h) pools them over a
// benchmark's sub-scenes, pairs and scans.
//
// Definitions (pooled over every sub-scene, pair or scan measured):
// - exact twin share: points of sub-scene A whose xyz equals a point of the overlapping B;
// - within 1 cm share: points of A closer than 1 cm to a point of B;
// - shared-object distance: for points of A on objects listed in both A and B, the distance to
//   the nearest point of B (any object); the median in cm;
// - count ratio: per object listed in both A and B, min/max of its point counts;
// - repeat share: (points - distinct xyz) / points within one sub-scene (draws with replacement);
// - unannotated share: points with object id 0;
// - bag uniqueness: per scan, objects whose attribute-word bag (all kinds together) no other
//   object of the scan has, objects with no word, objects unique by (label, bag).
//
// Thread-safety: pure functions.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <unordered_set>
#include <vector>

#include <Eigen/Core>

#include "sgalign/core/scene_graph.h"

namespace sgalign {

struct PairPointCounts {
  std::size_t points = 0;  // of A
  std::size_t exact_twins = 0;
  std::size_t within_1cm = 0;
  std::vector<float> shared_object_distances;  // metres, one per point of A on a shared object
};
// A and B in one frame; a_ids holds one object id per point of A. Counts are added to `out`.
void MeasurePairPoints(const std::vector<Eigen::Vector3f>& a,
                       const std::vector<std::int32_t>& a_ids,
                       const std::vector<Eigen::Vector3f>& b,
                       const std::unordered_set<std::int32_t>& shared_ids, PairPointCounts& out);

// Ids of the objects listed in both graphs (any point count), and per such object
// min/max of its point counts in the two.
std::unordered_set<std::int32_t> SharedObjectIds(const SceneGraph& a, const SceneGraph& b);
std::vector<double> SharedObjectCountRatios(const SceneGraph& a, const SceneGraph& b);

// Points that repeat another point of the same cloud exactly: points - distinct xyz.
std::size_t RepeatedPoints(const std::vector<Eigen::Vector3f>& points);

struct BagCounts {
  std::size_t objects = 0;
  std::size_t unique_bag = 0;
  std::size_t empty_bag = 0;
  std::size_t unique_label_bag = 0;
};
// Adds one scan's objects to `out`.
void MeasureAttributeBags(const SceneGraph& scan, BagCounts& out);

// One row of the table: the generated value, the real figure as text, and the tolerance band
// [lo, hi] the value must lie in.
struct RealismRow {
  std::string key;   // JSON key
  std::string name;  // as printed
  double value = 0;
  std::string real;
  double lo = 0;
  double hi = 0;
  bool inside = false;
  std::string detail;  // more of the distribution, printed after the value (no tolerance)
};

struct RealismInputs {
  PairPointCounts pairs;
  std::vector<double> count_ratios;
  std::size_t subscene_points = 0;
  std::size_t repeated_points = 0;
  std::size_t unannotated_points = 0;
  std::vector<double> points_per_object;  // per listed object of every sub-scene
  BagCounts bags;
  double relationships_per_object = 0;
  double same_color = 0, same_shape = 0, same_object_type = 0;  // predicate shares
};

// The rows with the real figures and tolerances, in a fixed order.
std::vector<RealismRow> RealismRows(const RealismInputs& in);

}  // namespace sgalign
