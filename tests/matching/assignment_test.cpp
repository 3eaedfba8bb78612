#include "sgalign/matching/assignment.h"

#include <algorithm>
#include <limits>
#include <numeric>
#include <vector>

#include <gtest/gtest.h>

#include "tests/support/synthetic_scenes.h"

namespace sgalign {
namespace {

constexpr float kForbidden = -std::numeric_limits<float>::infinity();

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

std::vector<std::pair<int, int>> Pairs(const std::vector<AssignedPair>& a) {
  std::vector<std::pair<int, int>> out;
  for (const AssignedPair& p : a) out.emplace_back(p.src_row, p.ref_row);
  return out;
}

double Gain(const RowMatrixXf& s, const std::vector<AssignedPair>& a, float t) {
  double g = 0.0;
  for (const AssignedPair& p : a) g += s(p.src_row, p.ref_row) - t;
  return g;
}

// The best gain over every partial one-to-one assignment, by enumeration (small matrices only).
double BruteForceBestGain(const RowMatrixXf& s, float t, int row, std::vector<char>& used) {
  if (row == s.rows()) return 0.0;
  double best = BruteForceBestGain(s, t, row + 1, used);  // row left unmatched
  for (Eigen::Index j = 0; j < s.cols(); ++j) {
    if (used[static_cast<std::size_t>(j)] || !(s(row, j) > t) || !std::isfinite(s(row, j)))
      continue;
    used[static_cast<std::size_t>(j)] = 1;
    best = std::max(best, s(row, j) - t + BruteForceBestGain(s, t, row + 1, used));
    used[static_cast<std::size_t>(j)] = 0;
  }
  return best;
}

TEST(HungarianAssignment, FindsTheOptimumWhereGreedyBestPerRowCollides) {
  // Both rows prefer column 0; the optimum gives row 0 column 1 (0.8 + 0.85 > 0.9 + 0.1).
  const RowMatrixXf s = Rows({{0.9F, 0.8F}, {0.85F, 0.1F}});
  const auto a = HungarianAssignment(s, 0.F);
  EXPECT_EQ(Pairs(a), (std::vector<std::pair<int, int>>{{0, 1}, {1, 0}}));
  EXPECT_FLOAT_EQ(a[0].score, 0.8F);
  EXPECT_EQ(Pairs(BestPerSourceAssignment(s, 0.F)),
            (std::vector<std::pair<int, int>>{{0, 0}, {1, 0}}));
}

TEST(HungarianAssignment, SolvesAClassicThreeByThreeCostMatrix) {
  // Costs {{4,1,3},{2,0,5},{3,2,2}}: the optimum (cost 5) is (0,1), (1,0), (2,2). As scores
  // 10 - cost the maximum-gain assignment is the same.
  const RowMatrixXf s = Rows({{6, 9, 7}, {8, 10, 5}, {7, 8, 8}});
  EXPECT_EQ(Pairs(HungarianAssignment(s, 0.F)),
            (std::vector<std::pair<int, int>>{{0, 1}, {1, 0}, {2, 2}}));
}

TEST(HungarianAssignment, RectangularMatricesLeaveTheSurplusUnmatched) {
  const RowMatrixXf wide = Rows({{0.1F, 0.9F, 0.2F, 0.3F}, {0.8F, 0.7F, 0.1F, 0.2F}});
  EXPECT_EQ(Pairs(HungarianAssignment(wide, 0.F)),
            (std::vector<std::pair<int, int>>{{0, 1}, {1, 0}}));
  const RowMatrixXf tall = wide.transpose();
  const auto a = HungarianAssignment(tall, 0.F);
  EXPECT_EQ(Pairs(a), (std::vector<std::pair<int, int>>{{0, 1}, {1, 0}}));
  EXPECT_EQ(UnassignedRows(a, 4), (std::vector<int>{2, 3}));
  EXPECT_TRUE(UnassignedColumns(a, 2).empty());
}

TEST(HungarianAssignment, DustbinKeepsWeakAndForbiddenPairsUnmatched) {
  // Row 1's only good column is forbidden; row 2's best is below the threshold.
  const RowMatrixXf s = Rows({{0.9F, 0.2F, 0.1F}, {kForbidden, 0.3F, 0.2F}, {0.1F, 0.2F, 0.45F}});
  const auto a = HungarianAssignment(s, 0.5F);
  EXPECT_EQ(Pairs(a), (std::vector<std::pair<int, int>>{{0, 0}}));
  EXPECT_EQ(UnassignedRows(a, 3), (std::vector<int>{1, 2}));
  EXPECT_EQ(UnassignedColumns(a, 3), (std::vector<int>{1, 2}));
  // The dustbin is worth the threshold: one pair of 0.9 beats two of 0.6 and 0.55 at t = 0.5
  // (gain 0.4 vs 0.15), not at t = 0.
  const RowMatrixXf trade = Rows({{0.9F, 0.6F}, {0.55F, kForbidden}});
  EXPECT_EQ(Pairs(HungarianAssignment(trade, 0.5F)), (std::vector<std::pair<int, int>>{{0, 0}}));
  EXPECT_EQ(Pairs(HungarianAssignment(trade, 0.F)),
            (std::vector<std::pair<int, int>>{{0, 1}, {1, 0}}));
}

TEST(HungarianAssignment, MatchesBruteForceOnRandomRectangularMatrices) {
  SyntheticRng rng(11);
  for (int trial = 0; trial < 60; ++trial) {
    const int n = 1 + rng.Below(6);
    const int m = 1 + rng.Below(6);
    RowMatrixXf s(n, m);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < m; ++j)
        s(i, j) = rng.Uniform() < 0.15 ? kForbidden : rng.Uniform(-1.F, 1.F);
    const float t = rng.Uniform(-0.2F, 0.6F);
    const auto a = HungarianAssignment(s, t);
    std::vector<char> used(static_cast<std::size_t>(m), 0);
    EXPECT_NEAR(Gain(s, a, t), BruteForceBestGain(s, t, 0, used), 1e-5) << "trial " << trial;
    std::vector<char> col_used(static_cast<std::size_t>(m), 0);
    for (const AssignedPair& p : a) {
      EXPECT_GT(p.score, t);
      EXPECT_FALSE(col_used[static_cast<std::size_t>(p.ref_row)]) << "column used twice";
      col_used[static_cast<std::size_t>(p.ref_row)] = 1;
    }
  }
}

TEST(HungarianAssignment, EmptyMatricesGiveNoPairs) {
  EXPECT_TRUE(HungarianAssignment(RowMatrixXf(0, 3), 0.F).empty());
  EXPECT_TRUE(HungarianAssignment(RowMatrixXf(3, 0), 0.F).empty());
}

TEST(MutualNearestAssignment, KeepsOnlyPairsThatChooseEachOther) {
  // Row 0 and row 1 both prefer column 0, which prefers row 0; row 2 and column 2 agree but
  // their score is below the threshold.
  const RowMatrixXf s = Rows({{0.9F, 0.1F, 0.0F}, {0.8F, 0.7F, 0.0F}, {0.0F, 0.1F, 0.3F}});
  const auto a = MutualNearestAssignment(s, 0.4F);
  EXPECT_EQ(Pairs(a), (std::vector<std::pair<int, int>>{{0, 0}}));
  EXPECT_EQ(Pairs(MutualNearestAssignment(s, 0.2F)),
            (std::vector<std::pair<int, int>>{{0, 0}, {2, 2}}));
  const RowMatrixXf forbidden = Rows({{kForbidden, 0.6F}, {0.7F, 0.2F}});
  EXPECT_EQ(Pairs(MutualNearestAssignment(forbidden, 0.F)),
            (std::vector<std::pair<int, int>>{{0, 1}, {1, 0}}));
}

}  // namespace
}  // namespace sgalign
