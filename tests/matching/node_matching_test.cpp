#include "sgalign/matching/node_matching.h"

#include <gtest/gtest.h>

namespace sgalign {
namespace {

RowMatrixXf Rows(std::initializer_list<std::initializer_list<float>> rows) {
  RowMatrixXf m(static_cast<Eigen::Index>(rows.size()),
                static_cast<Eigen::Index>(rows.begin()->size()));
  Eigen::Index i = 0;
  for (const auto& r : rows) {
    Eigen::Index j = 0;
    for (float v : r) m(i, j++) = v;
    ++i;
  }
  return m;
}

TEST(NodeMatchingTest, CosineSimilarityIgnoresScale) {
  const RowMatrixXf s = CosineSimilarity(Rows({{2, 0}, {0, 3}}), Rows({{5, 0}, {1, 1}}));
  EXPECT_NEAR(s(0, 0), 1.F, 1e-6F);
  EXPECT_NEAR(s(1, 0), 0.F, 1e-6F);
  EXPECT_NEAR(s(1, 1), 1.F / std::sqrt(2.F), 1e-6F);
}

TEST(NodeMatchingTest, TopKListsReferenceCandidatesBestFirstWithTheirIds) {
  const PairSimilarity sim =
      ComputePairSimilarity(Rows({{1, 0, 0}, {0, 1, 0}}), Rows({{0, 1, 0.1F}, {1, 0.2F, 0}, {0, 0, 1}}));
  const auto matches = TopKMatches(sim, {10, 11}, {20, 21, 22}, 2);
  ASSERT_EQ(matches.size(), 2U);
  EXPECT_EQ(matches[0].src_id, 10);
  ASSERT_EQ(matches[0].candidates.size(), 2U);
  EXPECT_EQ(matches[0].candidates[0].ref_id, 21);
  EXPECT_EQ(matches[1].candidates[0].ref_id, 20);
  EXPECT_GE(matches[0].candidates[0].score, matches[0].candidates[1].score);
}

TEST(NodeMatchingTest, SelfMatchDetectedWhenAnOwnNodeIsCloserThanAnyReferenceNode) {
  // Two identical source chairs: each one's best union candidate is its twin.
  const PairSimilarity sim = ComputePairSimilarity(Rows({{1, 0}, {1, 0.01F}}), Rows({{0.5F, 1}}));
  const auto matches = TopKMatches(sim, {1, 2}, {7}, 1);
  EXPECT_TRUE(matches[0].best_is_in_own_graph);
  EXPECT_TRUE(matches[1].best_is_in_own_graph);
  EXPECT_FLOAT_EQ(AlignmentScore(matches, 1), 0.F);
}

TEST(NodeMatchingTest, AlignmentScoreCountsSourceNodesMatchedIntoTheReference) {
  const PairSimilarity sim =
      ComputePairSimilarity(Rows({{1, 0, 0}, {0, 1, 0}}), Rows({{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {0, 0.1F, 1}}));
  const auto matches = TopKMatches(sim, {1, 2}, {1, 2, 3, 4}, 1);
  EXPECT_FLOAT_EQ(AlignmentScore(matches, 4), 0.5F);
  EXPECT_FLOAT_EQ(AlignmentScore(matches, 0), 0.F);
}

}  // namespace
}  // namespace sgalign
