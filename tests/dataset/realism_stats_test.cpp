// Each realism statistic on a hand-made input whose answer is known.
#include "sgalign/dataset/realism_stats.h"

#include <algorithm>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace sgalign {
namespace {

SceneObject Object(std::int32_t id, const std::string& label, AttributeMap attributes,
                   std::size_t points) {
  SceneObject o;
  o.id = id;
  o.label = label;
  o.attributes = std::move(attributes);
  for (std::size_t i = 0; i < points; ++i)
    o.points.xyz.emplace_back(static_cast<float>(i), 0.0F, 0.0F);
  return o;
}

const RealismRow& Find(const std::vector<RealismRow>& rows, const std::string& key) {
  const auto it =
      std::find_if(rows.begin(), rows.end(), [&](const RealismRow& r) { return r.key == key; });
  EXPECT_NE(it, rows.end()) << key;
  return *it;
}

TEST(RealismStats, PairPointsCountTwinsNearPointsAndSharedDistances) {
  // A: four points. B: a twin of a0, a point 5 mm from a1, one 3 cm from a2; a3 is 1 m away.
  const std::vector<Eigen::Vector3f> a = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {3, 1, 0}};
  const std::vector<std::int32_t> a_ids = {7, 7, 8, 0};
  const std::vector<Eigen::Vector3f> b = {{0, 0, 0}, {1.005F, 0, 0}, {2, 0.03F, 0}, {3, 0, 0}};
  PairPointCounts counts;
  MeasurePairPoints(a, a_ids, b, {7}, counts);
  EXPECT_EQ(counts.points, 4U);
  EXPECT_EQ(counts.exact_twins, 1U);
  EXPECT_EQ(counts.within_1cm, 2U);  // the twin and the 5 mm one
  ASSERT_EQ(counts.shared_object_distances.size(), 2U) << "only object 7 is shared";
  EXPECT_FLOAT_EQ(counts.shared_object_distances[0], 0.0F);
  EXPECT_NEAR(counts.shared_object_distances[1], 0.005F, 1e-5F);
  // Counts add up over pairs; an empty B adds points only.
  MeasurePairPoints(a, a_ids, {}, {7}, counts);
  EXPECT_EQ(counts.points, 8U);
  EXPECT_EQ(counts.exact_twins, 1U);
}

TEST(RealismStats, SharedObjectsAndTheirCountRatios) {
  SceneGraph a, b;
  a.objects = {Object(1, "chair", {}, 10), Object(2, "table", {}, 40), Object(3, "bed", {}, 5)};
  b.objects = {Object(2, "table", {}, 10), Object(1, "chair", {}, 10), Object(4, "lamp", {}, 8),
               Object(3, "bed", {}, 0)};
  const auto shared = SharedObjectIds(a, b);
  EXPECT_EQ(shared, (std::unordered_set<std::int32_t>{1, 2}))
      << "an object without points is not there";
  std::vector<double> ratios = SharedObjectCountRatios(a, b);
  std::sort(ratios.begin(), ratios.end());
  ASSERT_EQ(ratios.size(), 2U);
  EXPECT_DOUBLE_EQ(ratios[0], 0.25);  // table 10 / 40
  EXPECT_DOUBLE_EQ(ratios[1], 1.0);   // chair 10 / 10
}

TEST(RealismStats, RepeatedPointsArePointsLessDistinctOnes) {
  EXPECT_EQ(RepeatedPoints({}), 0U);
  EXPECT_EQ(RepeatedPoints({{0, 0, 0}, {1, 0, 0}}), 0U);
  EXPECT_EQ(RepeatedPoints({{0, 0, 0}, {0, 0, 0}, {0, 0, 0}, {1, 0, 0}, {1, 0, 0}, {2, 0, 0}}), 3U);
}

TEST(RealismStats, AttributeBagsUniqueEmptyAndUniqueWithTheLabel) {
  SceneGraph scan;
  scan.objects = {
      Object(1, "chair", {{"color", {"red"}}}, 1),
      Object(2, "table", {{"color", {"red"}}}, 1),  // same bag as 1, other label
      Object(3, "chair", {{"color", {"blue"}}, {"shape", {"round"}}}, 1),  // unique bag
      Object(4, "chair", {}, 1),  // empty, shared with 5 and 6
      Object(5, "lamp", {}, 1),
      Object(6, "lamp", {{"color", {}}}, 1),  // a kind with no word is an empty bag
      Object(7, "sofa", {{"shape", {"round"}}, {"color", {"blue"}}},
             1),  // same words as 3, other label
  };
  BagCounts counts;
  MeasureAttributeBags(scan, counts);
  EXPECT_EQ(counts.objects, 7U);
  EXPECT_EQ(counts.empty_bag, 3U);
  EXPECT_EQ(counts.unique_bag, 0U) << "every bag here is held by two objects or more";
  // unique by (label, bag): 1, 2, 3, 4, 7 (the two lamps share an empty bag)
  EXPECT_EQ(counts.unique_label_bag, 5U);
  SceneGraph other;
  other.objects = {Object(1, "chair", {{"color", {"red"}}}, 1)};
  MeasureAttributeBags(other, counts);  // scans are measured one by one
  EXPECT_EQ(counts.objects, 8U);
  EXPECT_EQ(counts.unique_bag, 1U);
}

TEST(RealismStats, RowsHoldEveryFigureWithItsRealValueAndTolerance) {
  RealismInputs in;
  in.pairs.points = 1000;
  in.pairs.exact_twins = 0;
  in.pairs.within_1cm = 50;
  in.pairs.shared_object_distances = {0.01F, 0.03F, 0.04F, 0.09F, 0.5F};  // median 4 cm
  in.count_ratios = {0.05, 0.1, 0.3, 0.5, 0.9};                           // median 0.3, p25 0.1
  in.subscene_points = 1000;
  in.repeated_points = 570;
  in.unannotated_points = 200;  // 0.2: outside 0.03-0.10
  in.points_per_object = {100, 500, 700};
  in.bags = {100, 60, 18, 76};
  in.relationships_per_object = 11.0;
  in.same_color = 0.235;
  in.same_shape = 0.171;
  in.same_object_type = 0.2;  // outside +-15 % of 0.109
  const std::vector<RealismRow> rows = RealismRows(in);
  ASSERT_EQ(rows.size(), 15U);
  EXPECT_DOUBLE_EQ(Find(rows, "within_1cm_share").value, 0.05);
  EXPECT_NEAR(Find(rows, "shared_object_nn_median_cm").value, 4.0, 1e-5);
  EXPECT_DOUBLE_EQ(Find(rows, "count_ratio_median").value, 0.3);
  EXPECT_DOUBLE_EQ(Find(rows, "count_ratio_p25").value, 0.1);
  EXPECT_DOUBLE_EQ(Find(rows, "repeat_share").value, 0.57);
  EXPECT_DOUBLE_EQ(Find(rows, "points_per_object_median").value, 500.0);
  EXPECT_DOUBLE_EQ(Find(rows, "unique_bag_share").value, 0.6);
  EXPECT_DOUBLE_EQ(Find(rows, "empty_bag_share").value, 0.18);
  EXPECT_DOUBLE_EQ(Find(rows, "unique_label_bag_share").value, 0.76);
  for (const RealismRow& r : rows) {
    EXPECT_FALSE(r.real.empty()) << r.key;
    EXPECT_LE(r.lo, r.hi) << r.key;
    const bool expected_outside = r.key == "unannotated_share" || r.key == "same_object_type_share";
    EXPECT_EQ(r.inside, !expected_outside) << r.key << " " << r.value;
  }
  EXPECT_NEAR(Find(rows, "relationships_per_object").lo, 11.2 * 0.85, 1e-9);
  EXPECT_NEAR(Find(rows, "relationships_per_object").hi, 11.2 * 1.15, 1e-9);
}

TEST(RealismStats, EmptyInputsGiveZerosNotCrashes) {
  const std::vector<RealismRow> rows = RealismRows(RealismInputs{});
  ASSERT_EQ(rows.size(), 15U);
  for (const RealismRow& r : rows) EXPECT_EQ(r.value, 0.0) << r.key;
}

}  // namespace
}  // namespace sgalign
