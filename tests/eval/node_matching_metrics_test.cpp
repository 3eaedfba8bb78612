#include "sgalign/eval/node_matching_metrics.h"

#include <gtest/gtest.h>

namespace sgalign {
namespace {

// Builds similarities directly (no embeddings): src_ref and src_src given by hand.
PairSimilarity Sim(RowMatrixXf src_ref, RowMatrixXf src_src) {
  return {std::move(src_ref), std::move(src_src)};
}

TEST(NodeMatchingMetricsTest, PerfectMatchingGivesMrrOneAndFullRecall) {
  RowMatrixXf sr(2, 2);
  sr << 0.9F, 0.1F, 0.2F, 0.8F;
  RowMatrixXf ss(2, 2);
  ss << 1.F, 0.3F, 0.3F, 1.F;
  NodeMatchingAccumulator acc;
  acc.AddPair(Sim(sr, ss), {{0, 0}, {1, 1}}, "room");
  const NodeMatchingMetrics m = acc.Finish();
  EXPECT_EQ(m.anchors, 2);
  EXPECT_DOUBLE_EQ(m.mrr, 1.0);
  EXPECT_DOUBLE_EQ(m.hits[0], 1.0);
  EXPECT_DOUBLE_EQ(m.sgar_top2, 1.0);
  EXPECT_DOUBLE_EQ(m.sgar_all, 1.0);
  EXPECT_DOUBLE_EQ(m.igar, 0.0);
}

TEST(NodeMatchingMetricsTest, UnionCandidatesIncludeOwnGraphNodesAndCountSelfMatches) {
  // Source anchor 0's twin (source row 1) is more similar than its true counterpart (ref 0).
  RowMatrixXf sr(2, 2);
  sr << 0.7F, 0.1F, 0.1F, 0.9F;
  RowMatrixXf ss(2, 2);
  ss << 1.F, 0.8F, 0.8F, 1.F;
  NodeMatchingAccumulator acc;
  acc.AddPair(Sim(sr, ss), {{0, 0}, {1, 1}}, "room");
  const NodeMatchingMetrics m = acc.Finish();
  // Anchor 0: rank 2 in the union (twin first), rank 1 among reference nodes only.
  EXPECT_DOUBLE_EQ(m.mrr, (0.5 + 1.0) / 2);
  EXPECT_DOUBLE_EQ(m.mrr_ref_only, 1.0);
  EXPECT_DOUBLE_EQ(m.hits[0], 0.5);
  EXPECT_DOUBLE_EQ(m.hits[1], 1.0);
  EXPECT_DOUBLE_EQ(m.igar, 0.5);
  // Most confident prediction (row 1, 0.9) is right; the next (row 0, self-match) is wrong.
  EXPECT_DOUBLE_EQ(m.sgar_top50, 1.0);
  EXPECT_DOUBLE_EQ(m.sgar_top2, 0.0);
  EXPECT_DOUBLE_EQ(m.sgar_all, 0.0);
}

TEST(NodeMatchingMetricsTest, TiesCountAgainstTheTrueCounterpart) {
  // Every node the same vector: every similarity 1. Three reference candidates and one other
  // source node tie with the truth, so its rank is the last one in either candidate set.
  RowMatrixXf sr = RowMatrixXf::Constant(2, 3, 1.F);
  RowMatrixXf ss = RowMatrixXf::Constant(2, 2, 1.F);
  const std::vector<AnchorRanking> r = RankAnchors(Sim(sr, ss), {{0, 1}});
  ASSERT_EQ(r.size(), 1U);
  EXPECT_EQ(r[0].rank_ref_only, 3);
  EXPECT_EQ(r[0].rank_union, 4);
}

TEST(NodeMatchingMetricsTest, MetricsAreMicroAveragedOverAnchorsAndMacroOverPairsForSgar) {
  RowMatrixXf sr1(1, 3);
  sr1 << 0.2F, 0.9F, 0.5F;  // truth col 0 has rank 3
  RowMatrixXf ss1(1, 1);
  ss1 << 1.F;
  RowMatrixXf sr2(3, 1);
  sr2 << 0.9F, 0.8F, 0.7F;
  RowMatrixXf ss2 = RowMatrixXf::Identity(3, 3);
  NodeMatchingAccumulator a;
  a.AddPair(Sim(sr1, ss1), {{0, 0}}, "room a");
  NodeMatchingAccumulator b;
  b.AddPair(Sim(sr2, ss2), {{0, 0}, {1, 0}, {2, 0}}, "room b");
  a.Merge(b);
  const NodeMatchingMetrics m = a.Finish();
  EXPECT_EQ(m.pairs, 2);
  EXPECT_EQ(m.anchors, 4);
  EXPECT_NEAR(m.mrr, (1.0 / 3 + 3.0) / 4, 1e-12);
  EXPECT_DOUBLE_EQ(m.hits[2], 1.0);
  EXPECT_DOUBLE_EQ(m.hits[0], 0.75);
  EXPECT_DOUBLE_EQ(m.sgar_all, 0.5);
}

// The intervals resample rooms: pairs of two rooms that disagree give an interval around the
// estimate with the two rooms' values at its ends, not a point.
TEST(NodeMatchingMetricsTest, IntervalsResampleThePairsRooms) {
  RowMatrixXf right(1, 2);
  right << 0.9F, 0.1F;
  RowMatrixXf wrong(1, 2);
  wrong << 0.1F, 0.9F;
  const RowMatrixXf self = RowMatrixXf::Identity(1, 1);
  NodeMatchingAccumulator acc;
  for (int k = 0; k < 3; ++k) {
    acc.AddPair(Sim(right, self), {{0, 0}}, "room a");
    acc.AddPair(Sim(wrong, self), {{0, 0}}, "room b");
  }
  const NodeMatchingMetrics m = acc.Finish();
  EXPECT_DOUBLE_EQ(m.hits[0], 0.5);
  EXPECT_LT(m.hits1_ci[0], m.hits[0]);
  EXPECT_GT(m.hits1_ci[1], m.hits[0]);
  EXPECT_GE(m.hits1_ci[0], 0.0);
  EXPECT_LE(m.hits1_ci[1], 1.0);
  EXPECT_LT(m.mrr_ci[0], m.mrr_ci[1]);
}

}  // namespace
}  // namespace sgalign
