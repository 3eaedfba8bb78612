#include "sgalign/geometry/coarse_alignment.h"

#include <algorithm>
#include <vector>

#include <gtest/gtest.h>

#include "sgalign/geometry/metrics/registration_metrics.h"
#include "sgalign/geometry/rigid_transform.h"
#include "tests/support/synthetic_scenes.h"

namespace sgalign {
namespace {

struct CentreCase {
  std::vector<Eigen::Vector3f> src, ref;
  std::vector<CandidateMatch> candidates;
  std::vector<int> correct;  // indices of the correct candidates
  Eigen::Matrix4f gt;
};

// 12 object centres in a 6 m x 5 m room; the reference sees them moved by `gt` with 5 cm of
// centre noise (partial views). Candidates: every correct match, plus `wrong` random wrong ones
// (some with a higher score than the correct ones).
CentreCase MakeCase(const Eigen::Matrix4f& gt, int wrong, std::uint64_t seed) {
  SyntheticRng rng(seed);
  CentreCase c;
  c.gt = gt;
  for (int i = 0; i < 12; ++i) {
    const Eigen::Vector3f p(rng.Uniform(0, 6), rng.Uniform(0, 5), rng.Uniform(0, 1.5F));
    c.src.push_back(p);
    c.ref.push_back(TransformPoint(gt, p) + Eigen::Vector3f(rng.Normal(0.03F), rng.Normal(0.03F), rng.Normal(0.03F)));
    c.correct.push_back(static_cast<int>(c.candidates.size()));
    c.candidates.push_back({i, i, 0.7F});
  }
  for (int k = 0; k < wrong; ++k) {
    const int s = rng.Below(12);
    int r = rng.Below(12);
    if (r == s) r = (r + 1) % 12;
    c.candidates.push_back({s, r, 0.9F});
  }
  return c;
}

TEST(VerifyMatchesGeometrically, RecoversYawAndTranslationAndFlagsInconsistentCandidates) {
  const Eigen::Matrix4f gt = YawTranslationTransform(2.2F, {3.F, -1.5F, 0.2F});
  const CentreCase c = MakeCase(gt, 10, 1);
  const auto a = VerifyMatchesGeometrically(c.src, c.ref, c.candidates, VerificationConfig{});
  ASSERT_TRUE(a.ok()) << a.status().ToString();
  ASSERT_TRUE(a->success) << a->failure_reason;
  EXPECT_LT(RelativeRotationErrorDeg(a->transform, gt), 1.0);
  EXPECT_LT(RelativeTranslationErrorCm(a->transform, gt), 5.0);
  EXPECT_EQ(a->consistent_sources, 12);
  // Every correct candidate is consistent; every wrong one lands far from its reference.
  for (int i : c.correct) EXPECT_TRUE(std::binary_search(a->consistent.begin(), a->consistent.end(), i)) << i;
  for (std::size_t i = c.correct.size(); i < c.candidates.size(); ++i) {
    EXPECT_FALSE(std::binary_search(a->consistent.begin(), a->consistent.end(), static_cast<int>(i))) << i;
    EXPECT_FLOAT_EQ(a->rescored[i], 0.F);
    EXPECT_GT(a->residuals[i], 0.3F);
  }
  for (int i : c.correct) EXPECT_GT(a->rescored[static_cast<std::size_t>(i)], 0.F);
}

TEST(VerifyMatchesGeometrically, RandomSamplingFindsTheSameAnswerAsExhaustiveSearch) {
  const Eigen::Matrix4f gt = YawTranslationTransform(-1.F, {0.5F, 2.F, 0.F});
  const CentreCase c = MakeCase(gt, 20, 2);
  VerificationConfig sampled;
  sampled.max_exhaustive_samples = 0;  // force random sampling
  const auto a = VerifyMatchesGeometrically(c.src, c.ref, c.candidates, sampled);
  const auto b = VerifyMatchesGeometrically(c.src, c.ref, c.candidates, VerificationConfig{});
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_TRUE(a->success && b->success);
  EXPECT_EQ(a->consistent, b->consistent);
  EXPECT_LT(RelativeRotationErrorDeg(a->transform, gt), 1.0);
}

// Scores are computed in blocks of 16 source objects and a hypothesis' scoring stops once it
// cannot reach the best one's count of sources: with 40 sources (three blocks, the last one
// partial), 0 to 4 wrong candidates each, and 8 sources whose only candidates are wrong, the
// answer is still every source with its correct candidate, each candidate's residual as the
// transform gives it.
TEST(VerifyMatchesGeometrically, ManySourcesInSeveralBlocksKeepEveryConsistentSource) {
  SyntheticRng rng(11);
  const Eigen::Matrix4f gt = YawTranslationTransform(0.8F, {-2.F, 1.F, 0.1F});
  constexpr int kObjects = 40;
  std::vector<Eigen::Vector3f> src, ref;
  for (int i = 0; i < kObjects; ++i) {
    const Eigen::Vector3f p(rng.Uniform(0, 9), rng.Uniform(0, 7), rng.Uniform(0, 1.5F));
    src.push_back(p);
    ref.push_back(TransformPoint(gt, p) +
                  Eigen::Vector3f(rng.Normal(0.03F), rng.Normal(0.03F), rng.Normal(0.03F)));
  }
  std::vector<CandidateMatch> candidates;
  int with_correct = 0;
  for (int i = 0; i < kObjects; ++i) {
    const bool correct = i % 5 != 0;  // 8 sources without their counterpart
    if (correct) {
      candidates.push_back({i, i, 0.7F});
      ++with_correct;
    }
    const int wrong = correct ? rng.Below(5) : 1 + rng.Below(4);
    for (int k = 0; k < wrong; ++k) {
      const int r = (i + 1 + rng.Below(kObjects - 1)) % kObjects;
      candidates.push_back({i, r, 0.9F});
    }
  }
  const auto a = VerifyMatchesGeometrically(src, ref, candidates, VerificationConfig{});
  ASSERT_TRUE(a.ok()) << a.status().ToString();
  ASSERT_TRUE(a->success) << a->failure_reason;
  EXPECT_LT(RelativeRotationErrorDeg(a->transform, gt), 1.0);
  EXPECT_LT(RelativeTranslationErrorCm(a->transform, gt), 5.0);
  EXPECT_GE(a->consistent_sources, with_correct);
  for (std::size_t k = 0; k < candidates.size(); ++k) {
    const CandidateMatch& c = candidates[k];
    const float residual = (TransformPoint(a->transform, src[static_cast<std::size_t>(c.src_index)]) -
                            ref[static_cast<std::size_t>(c.ref_index)])
                               .norm();
    EXPECT_NEAR(a->residuals[k], residual, 1e-4F) << k;
    if (c.src_index == c.ref_index) {
      EXPECT_TRUE(std::binary_search(a->consistent.begin(), a->consistent.end(), static_cast<int>(k)))
          << k;
    }
  }
}

TEST(VerifyMatchesGeometrically, SixDofModelRecoversATiltedTransform) {
  SyntheticRng rng(3);
  const Eigen::Matrix4f gt = RandomRigidTransform(rng, 3.F);
  const CentreCase c = MakeCase(gt, 8, 4);
  VerificationConfig cfg;
  cfg.model = CoarseModel::kRigid;
  const auto a = VerifyMatchesGeometrically(c.src, c.ref, c.candidates, cfg);
  ASSERT_TRUE(a.ok());
  ASSERT_TRUE(a->success) << a->failure_reason;
  EXPECT_LT(RelativeRotationErrorDeg(a->transform, gt), 2.0);
  EXPECT_LT(RelativeTranslationErrorCm(a->transform, gt), 10.0);
  EXPECT_EQ(a->consistent_sources, 12);
}

TEST(VerifyMatchesGeometrically, TooFewConsistentMatchesIsAFailure) {
  // Two correct matches agree with each other, but two are below the required three.
  const Eigen::Matrix4f gt = YawTranslationTransform(0.5F, {1, 1, 0});
  const std::vector<Eigen::Vector3f> src = {{0, 0, 0}, {3, 0, 0}, {0, 4, 0}};
  std::vector<Eigen::Vector3f> ref = TransformPoints(gt, src);
  ref[2] += Eigen::Vector3f(2.F, 0, 0);  // the third match is wrong
  const std::vector<CandidateMatch> cand = {{0, 0, 1.F}, {1, 1, 1.F}, {2, 2, 1.F}};
  const auto a = VerifyMatchesGeometrically(src, ref, cand, VerificationConfig{});
  ASSERT_TRUE(a.ok());
  EXPECT_FALSE(a->success);
  EXPECT_EQ(a->consistent_sources, 2);
  EXPECT_TRUE(a->transform.isIdentity());
  EXPECT_NE(a->failure_reason.find("need 3"), std::string::npos);
}

TEST(VerifyMatchesGeometrically, OneCandidateIsTooFewForASample) {
  const std::vector<Eigen::Vector3f> p = {{0, 0, 0}};
  const std::vector<CandidateMatch> cand = {{0, 0, 1.F}};
  const auto a = VerifyMatchesGeometrically(p, p, cand, VerificationConfig{});
  ASSERT_TRUE(a.ok());
  EXPECT_FALSE(a->success);
}

TEST(VerifyMatchesGeometrically, AnIndexOutsideTheCentresIsAnInvalidArgument) {
  const std::vector<Eigen::Vector3f> p = {{0, 0, 0}, {1, 0, 0}};
  const std::vector<CandidateMatch> cand = {{0, 0, 1.F}, {1, 5, 1.F}};
  const auto a = VerifyMatchesGeometrically(p, p, cand, VerificationConfig{});
  ASSERT_FALSE(a.ok());
  EXPECT_EQ(a.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(a.status().message().find("reference index 5"), std::string::npos);
}

TEST(ObjectCentroids, AreTheMeansOfEachObjectsPoints) {
  SceneGraph g;
  SceneObject a;
  a.points.xyz = {{0, 0, 0}, {2, 0, 0}};
  SceneObject b;
  b.points.xyz = {{1, 1, 1}};
  g.objects = {a, b};
  const auto c = ObjectCentroids(g);
  ASSERT_EQ(c.size(), 2U);
  EXPECT_TRUE(c[0].isApprox(Eigen::Vector3f(1, 0, 0)));
  EXPECT_TRUE(c[1].isApprox(Eigen::Vector3f(1, 1, 1)));
}

}  // namespace
}  // namespace sgalign
