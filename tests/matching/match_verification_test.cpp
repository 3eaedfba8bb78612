#include "sgalign/matching/match_verification.h"

#include <vector>

#include <gtest/gtest.h>

#include "sgalign/geometry/metrics/registration_metrics.h"
#include "sgalign/geometry/rigid_transform.h"
#include "tests/support/synthetic_scenes.h"

namespace sgalign {
namespace {

// 12 source objects in a 6 m x 5 m room (apart from each other) plus 2 the reference lacks; the
// reference holds the 12 moved by `gt` (3 cm of centre noise) plus 2 of its own. Similarity: 0.7
// for the true pair, and for 5 sources a wrong reference object scores 0.9 (the model's top-1 is
// wrong); the rest are low, spread so that no two are equal.
struct Case {
  RowMatrixXf sim;
  RowPoints src, ref;
  Eigen::Matrix4f gt;
};

Case MakeCase(const Eigen::Matrix4f& gt, std::uint64_t seed) {
  SyntheticRng rng(seed);
  Case c;
  c.gt = gt;
  const int n = 14;
  const int m = 14;
  c.src.resize(n, 3);
  c.ref.resize(m, 3);
  for (int i = 0; i < n; ++i) {
    // One object per cell of a 4 x 4 grid, so that no two centres are within 0.4 m.
    const Eigen::Vector3f p(1.5F * static_cast<float>(i % 4) + rng.Uniform(0.2F, 1.3F),
                            1.25F * static_cast<float>(i / 4) + rng.Uniform(0.2F, 1.05F),
                            rng.Uniform(0, 1.5F));
    c.src.row(i) = p.transpose();
    if (i < 12) {
      c.ref.row(i) = (TransformPoint(gt, p) +
                      Eigen::Vector3f(rng.Normal(0.03F), rng.Normal(0.03F), rng.Normal(0.03F)))
                         .transpose();
    }
  }
  c.ref.row(12) = TransformPoint(gt, Eigen::Vector3f(7.F, 6.F, 0.5F)).transpose();
  c.ref.row(13) = TransformPoint(gt, Eigen::Vector3f(-1.F, 6.F, 0.5F)).transpose();
  c.sim.resize(n, m);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < m; ++j) c.sim(i, j) = 0.1F + 0.001F * static_cast<float>(i * m + j) / 10.F;
  for (int i = 0; i < 12; ++i) c.sim(i, i) = 0.7F;
  for (int i = 0; i < 5; ++i) c.sim(i, (i + 3) % 12) = 0.9F;
  return c;
}

// A fixed consistency threshold: the constructed centres have no objects to size.
MatchVerificationConfig Config() {
  MatchVerificationConfig config;
  config.min_similarity = 0.5F;
  config.size_factor = 0.F;
  return config;
}

TEST(VerifyAndAssign, RecoversTheMotionAndRanksTheConsistentCounterpartFirst) {
  const Eigen::Matrix4f gt = YawTranslationTransform(2.2F, {3.F, -1.5F, 0.2F});
  const Case c = MakeCase(gt, 3);
  // A bonus far above any similarity gap: every consistent candidate before every other.
  MatchVerificationConfig config = Config();
  config.consistency_bonus = 10.F;
  const auto v = VerifyAndAssign(c.sim, c.src, c.ref, config);
  ASSERT_TRUE(v.ok()) << v.status().ToString();
  ASSERT_TRUE(v->verified) << v->failure_reason;
  EXPECT_LT(RelativeRotationErrorDeg(v->transform, gt), 1.0);
  EXPECT_LT(RelativeTranslationErrorCm(v->transform, gt), 5.0);
  EXPECT_EQ(v->consistent_sources, 12);
  ASSERT_EQ(v->ranking.size(), 14U);
  for (int i = 0; i < 12; ++i) {
    const auto& r = v->ranking[static_cast<std::size_t>(i)];
    ASSERT_EQ(r.size(), 14U);
    EXPECT_EQ(r[0].ref_row, i) << "source " << i;
    EXPECT_TRUE(r[0].consistent);
    EXPECT_GT(r[0].rescored, 0.F);
    EXPECT_LE(r[0].rescored, r[0].score);
    EXPECT_FALSE(r[1].consistent);
  }
  // The model's wrong favourite of source 0 comes right after the consistent counterpart.
  EXPECT_EQ(v->ranking[0][1].ref_row, 3);
}

// The default bonus (0.1) weighs consistency against similarity: a look-alike the model prefers
// by a little loses to the consistent counterpart, a clear favourite keeps its place whether its
// centre agrees or not.
TEST(VerifyAndAssign, TheConsistencyBonusDecidesOnlyBetweenCloseSimilarities) {
  const Eigen::Matrix4f gt = YawTranslationTransform(0.9F, {-2.F, 1.F, 0.F});
  Case c = MakeCase(gt, 6);
  const MatchVerificationConfig config = Config();
  ASSERT_FLOAT_EQ(config.consistency_bonus, 0.1F);
  c.sim(1, 4) = 0.75F;  // source 1: a look-alike 0.05 above the true counterpart (0.7)
  // Source 0: the true counterpart is the clear favourite (0.95) but its centre moved 2 m (an
  // object seen in part); reference 12 sits where source 0 should be and scores 0.7.
  c.sim(0, 0) = 0.95F;
  c.sim(0, 3) = 0.2F;  // (MakeCase's wrong favourite of source 0)
  c.ref.row(0) += Eigen::RowVector3f(2.F, 0.F, 0.F);
  c.ref.row(12) = TransformPoint(gt, c.src.row(0).transpose()).transpose();
  c.sim(0, 12) = 0.7F;
  const auto v = VerifyAndAssign(c.sim, c.src, c.ref, config);
  ASSERT_TRUE(v.ok()) << v.status().ToString();
  ASSERT_TRUE(v->verified) << v->failure_reason;
  const auto& r1 = v->ranking[1];
  EXPECT_EQ(r1[0].ref_row, 1);
  EXPECT_TRUE(r1[0].consistent);
  EXPECT_EQ(r1[1].ref_row, 4);
  EXPECT_FALSE(r1[1].consistent);
  EXPECT_GT(r1[0].agreement, 0.5F);
  EXPECT_LE(r1[0].agreement, 1.F);
  // Source 4 (favourite 0.9 vs its own 0.7, a gap above the bonus) keeps the model's order.
  EXPECT_EQ(v->ranking[4][0].ref_row, 7);
  EXPECT_EQ(v->ranking[4][1].ref_row, 4);
  const auto& r0 = v->ranking[0];
  EXPECT_EQ(r0[0].ref_row, 0);
  EXPECT_FALSE(r0[0].consistent);
  EXPECT_EQ(r0[0].agreement, 0.F);
  EXPECT_EQ(r0[1].ref_row, 12);
  EXPECT_TRUE(r0[1].consistent);
}

TEST(VerifyAndAssign, HungarianAssignsTheTruePairsOneToOneAndLeavesTheRestUnmatched) {
  const Case c = MakeCase(YawTranslationTransform(-0.7F, {1.F, 2.F, 0.F}), 4);
  const auto v = VerifyAndAssign(c.sim, c.src, c.ref, Config());
  ASSERT_TRUE(v.ok());
  ASSERT_TRUE(v->verified) << v->failure_reason;
  ASSERT_EQ(v->assignment.size(), 12U);
  for (std::size_t a = 0; a < v->assignment.size(); ++a) {
    EXPECT_EQ(v->assignment[a].src_row, v->assignment[a].ref_row);
    EXPECT_TRUE(v->assignment_consistent[a]);
  }
  EXPECT_EQ(v->unmatched_src_rows, (std::vector<int>{12, 13}));
  EXPECT_EQ(v->unmatched_ref_rows, (std::vector<int>{12, 13}));
  EXPECT_TRUE(VerifiedOverlap(*v, 14, 14, 3, 0.2F));
  EXPECT_NEAR(VerifiedCoverage(*v, 14, 14), 12.F / 14.F, 1e-6F);
  EXPECT_FALSE(VerifiedOverlap(*v, 14, 14, 13, 0.2F));
  EXPECT_FALSE(VerifiedOverlap(*v, 14, 14, 3, 0.9F));
}

TEST(VerifyAndAssign, WithoutVerificationTheAssignmentFollowsTheSimilarities) {
  const Case c = MakeCase(YawTranslationTransform(1.F, {0.F, 0.F, 0.F}), 5);
  MatchVerificationConfig config = Config();
  config.verify = false;
  const auto v = VerifyAndAssign(c.sim, c.src, c.ref, config);
  ASSERT_TRUE(v.ok());
  EXPECT_FALSE(v->verified);
  EXPECT_TRUE(v->failure_reason.empty());
  EXPECT_EQ(v->ranking[0][0].ref_row, 3);  // the model's wrong favourite
  // Source 0 takes reference 3 (0.9), so source 3 keeps its own (0.7): both are assigned.
  bool found = false;
  for (const AssignedPair& p : v->assignment) {
    if (p.src_row == 0) {
      EXPECT_EQ(p.ref_row, 3);
      found = true;
    }
  }
  EXPECT_TRUE(found);
  EXPECT_FALSE(VerifiedOverlap(*v, 14, 14, 3, 0.2F));
}

TEST(VerifyAndAssign, FailedVerificationFallsBackToThePlainRankingWithAReason) {
  Case c = MakeCase(YawTranslationTransform(1.F, {0.F, 0.F, 0.F}), 6);
  // Reference centres unrelated to the source's: no motion explains 3 matches.
  SyntheticRng rng(99);
  for (Eigen::Index j = 0; j < c.ref.rows(); ++j) {
    c.ref.row(j) =
        Eigen::Vector3f(rng.Uniform(0, 60), rng.Uniform(0, 60), rng.Uniform(0, 20)).transpose();
  }
  const auto v = VerifyAndAssign(c.sim, c.src, c.ref, Config());
  ASSERT_TRUE(v.ok());
  EXPECT_FALSE(v->verified);
  EXPECT_FALSE(v->failure_reason.empty());
  EXPECT_TRUE(v->transform.isIdentity());
  EXPECT_EQ(v->ranking[0][0].ref_row, 3);
  EXPECT_FALSE(v->ranking[0][0].consistent);
  EXPECT_FALSE(v->assignment.empty());
}

TEST(VerifyAndAssign, LargerObjectsGetAWiderConsistencyThreshold) {
  const Eigen::Matrix4f gt = YawTranslationTransform(0.4F, {1.F, 0.5F, 0.F});
  Case c = MakeCase(gt, 8);
  // Source 5's counterpart is seen in part: its centre sits 0.8 m off.
  c.ref.row(5) += Eigen::RowVector3f(0.8F, 0.F, 0.F);
  std::vector<float> src_radii(14, 0.F);
  std::vector<float> ref_radii(14, 0.F);
  const auto fixed = VerifyAndAssign(c.sim, c.src, c.ref, Config(), src_radii, ref_radii);
  ASSERT_TRUE(fixed.ok() && fixed->verified);
  const float residual =
      (TransformPoint(fixed->transform, c.src.row(5).transpose()) - c.ref.row(5).transpose())
          .norm();
  ASSERT_GT(residual, 0.4F);
  EXPECT_FALSE(fixed->ranking[5][0].ref_row == 5 && fixed->ranking[5][0].consistent);
  // The threshold becomes 0.3 m + 2 radii: just short of the residual, then just past it (the
  // fit does not depend on the radii).
  MatchVerificationConfig sized = Config();
  sized.size_factor = 2.F;
  ref_radii[5] = (residual - 0.3F) / 2.F - 0.05F;
  const auto small = VerifyAndAssign(c.sim, c.src, c.ref, sized, src_radii, ref_radii);
  ASSERT_TRUE(small.ok() && small->verified);
  EXPECT_FALSE(small->ranking[5][0].ref_row == 5 && small->ranking[5][0].consistent);
  ref_radii[5] = (residual - 0.3F) / 2.F + 0.05F;
  const auto large = VerifyAndAssign(c.sim, c.src, c.ref, sized, src_radii, ref_radii);
  ASSERT_TRUE(large.ok() && large->verified);
  EXPECT_EQ(large->ranking[5][0].ref_row, 5);
  EXPECT_TRUE(large->ranking[5][0].consistent);
  // Sizes are needed when the factor is on.
  EXPECT_EQ(VerifyAndAssign(c.sim, c.src, c.ref, sized).status().code(),
            StatusCode::kInvalidArgument);
}

TEST(VerifyAndAssign, SizesThatDisagreeAreInvalidArgument) {
  const Case c = MakeCase(Eigen::Matrix4f::Identity(), 7);
  const RowPoints short_ref = c.ref.topRows(3);
  EXPECT_EQ(VerifyAndAssign(c.sim, c.src, short_ref, Config()).status().code(),
            StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace sgalign
