#include "sgalign/eval/verified_matching_metrics.h"

#include <utility>

#include <gtest/gtest.h>

namespace sgalign {
namespace {

// Two sources, three references; anchors (0, 0) and (1, 2); reference 1 has no counterpart.
VerifiedMatching Matching() {
  VerifiedMatching m;
  m.verified = true;
  m.ranking = {{{1, 0.9F, 0.F, false}, {0, 0.8F, 0.7F, true}, {2, 0.1F, 0.F, false}},
               {{2, 0.7F, 0.6F, true}, {0, 0.2F, 0.F, false}, {1, 0.1F, 0.F, false}}};
  return m;
}

const std::vector<std::array<int, 2>> kAnchors = {{0, 0}, {1, 2}};

TEST(VerifiedRankingAccumulator, RanksTheTrueCounterpartInTheReRankedList) {
  VerifiedRankingAccumulator acc;
  acc.AddPair(Matching(), kAnchors);
  const VerifiedRankingMetrics m = acc.Finish();
  EXPECT_EQ(m.anchors, 2);
  EXPECT_DOUBLE_EQ(m.mrr, (1.0 / 2.0 + 1.0) / 2.0);
  EXPECT_DOUBLE_EQ(m.hits[0], 0.5);
  EXPECT_DOUBLE_EQ(m.hits[1], 1.0);
  EXPECT_DOUBLE_EQ(m.verified_pairs, 1.0);
}

TEST(VerifiedRankingAccumulator, AlignsAPairWhereItsMostConfidentTopOnesAreRight) {
  // Matching(): the most confident top-1 (0.9) is wrong, so the pair aligns at no level.
  // Second pair: the more confident top-1 right, the other wrong: aligned at top-50% (1 of 2)
  // only. Third: both right.
  VerifiedMatching half;
  half.verified = true;
  half.ranking = {{{0, 0.95F, 0.F, false}, {1, 0.1F, 0.F, false}, {2, 0.1F, 0.F, false}},
                  {{0, 0.5F, 0.F, false}, {2, 0.4F, 0.F, false}, {1, 0.1F, 0.F, false}}};
  VerifiedMatching right = half;
  std::swap(right.ranking[1][0], right.ranking[1][1]);
  VerifiedRankingAccumulator acc;
  acc.AddPair(Matching(), kAnchors);
  VerifiedRankingAccumulator other;
  other.AddPair(half, kAnchors);
  other.AddPair(right, kAnchors);
  acc.Merge(other);
  const VerifiedRankingMetrics m = acc.Finish();
  EXPECT_EQ(m.pairs, 3);
  EXPECT_DOUBLE_EQ(m.sgar_top2, 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(m.sgar_top50, 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(m.sgar_all, 1.0 / 3.0);
}

TEST(AssignmentAccumulator, ScoresPairsAgainstAnchorsAndCountsUnmatchedNodesWithoutCounterpart) {
  VerifiedMatching m = Matching();
  m.assignment = {{0, 1, 0.9F}, {1, 2, 0.7F}};  // one wrong, one right
  m.unmatched_src_rows = {};
  m.unmatched_ref_rows = {0};
  AssignmentAccumulator acc;
  acc.AddPair(m, kAnchors, 2, 3);
  AssignmentMetrics a = acc.Finish();
  EXPECT_DOUBLE_EQ(a.precision, 0.5);
  EXPECT_DOUBLE_EQ(a.recall, 0.5);
  EXPECT_DOUBLE_EQ(a.f1, 0.5);
  EXPECT_EQ(a.without_counterpart, 1);          // reference 1
  EXPECT_DOUBLE_EQ(a.unmatched_accuracy, 0.0);  // it was assigned
  // Leaving reference 1 out: precision 1, recall 0.5, and it counts as correctly unmatched.
  m.assignment = {{1, 2, 0.7F}};
  m.unmatched_src_rows = {0};
  m.unmatched_ref_rows = {0, 1};
  AssignmentAccumulator second;
  second.AddPair(m, kAnchors, 2, 3);
  a = second.Finish();
  EXPECT_DOUBLE_EQ(a.precision, 1.0);
  EXPECT_DOUBLE_EQ(a.recall, 0.5);
  EXPECT_NEAR(a.f1, 2.0 / 3.0, 1e-12);
  EXPECT_DOUBLE_EQ(a.unmatched_accuracy, 1.0);
  acc.Merge(second);
  EXPECT_EQ(acc.Finish().assigned, 3);
}

TEST(AssignmentAccumulator, F1ByRoomPoolsToTheMicroF1) {
  VerifiedMatching m = Matching();
  m.assignment = {{0, 1, 0.9F}, {1, 2, 0.7F}};  // one wrong, one right
  AssignmentAccumulator acc;
  acc.AddPair(m, kAnchors, 2, 3, "room-a");
  m.assignment = {{1, 2, 0.7F}};  // right only
  AssignmentAccumulator other;
  other.AddPair(m, kAnchors, 2, 3, "room-b");
  acc.Merge(other);
  const AssignmentMetrics a = acc.Finish();
  // 2 correct of 3 assigned and 4 anchors: F1 = 2 * 2 / (3 + 4).
  EXPECT_NEAR(a.f1, 4.0 / 7.0, 1e-12);
  EXPECT_NEAR(a.f1_by_room.Ratio(), a.f1, 1e-12);
  EXPECT_EQ(a.f1_by_room.groups(), 2U);
  // Its interval resamples the two rooms: room b alone (F1 2 / 3) and room a alone (2 / 4)
  // bound it, and it holds the pooled figure.
  EXPECT_NEAR(a.f1_ci[1], 2.0 / 3.0, 1e-12);
  EXPECT_NEAR(a.f1_ci[0], 2.0 / 4.0, 1e-12);
  EXPECT_LE(a.f1_ci[0], a.f1);
  EXPECT_GE(a.f1_ci[1], a.f1);
}

}  // namespace
}  // namespace sgalign
