#include "sgalign/geometry/metrics/reconstruction_metrics.h"

#include <vector>

#include <gtest/gtest.h>

namespace sgalign {
namespace {

TEST(ReconstructionMetrics, PerfectReconstructionScoresOne) {
  const std::vector<Eigen::Vector3f> gt = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  const auto m = EvaluateReconstruction(gt, gt);
  ASSERT_TRUE(m.ok());
  EXPECT_DOUBLE_EQ(m->accuracy, 0.0);
  EXPECT_DOUBLE_EQ(m->completeness, 0.0);
  EXPECT_DOUBLE_EQ(m->precision, 1.0);
  EXPECT_DOUBLE_EQ(m->recall, 1.0);
  EXPECT_DOUBLE_EQ(m->f1, 1.0);
}

TEST(ReconstructionMetrics, AccuracyIsMeasuredFromThePredictionCompletenessFromTheTruth) {
  // Ground truth: 4 points on a line 1 m apart. Prediction: the first two, exact, plus one
  // stray point 0.5 m off the line next to the first.
  const std::vector<Eigen::Vector3f> gt = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {3, 0, 0}};
  const std::vector<Eigen::Vector3f> pred = {{0, 0, 0}, {1, 0, 0}, {0, 0.5F, 0}};
  const auto m = EvaluateReconstruction(pred, gt);
  ASSERT_TRUE(m.ok());
  // Acc: (0 + 0 + 0.5) / 3. Comp: (0 + 0 + 1 + 2) / 4.
  EXPECT_NEAR(m->accuracy, 0.5 / 3.0, 1e-7);
  EXPECT_NEAR(m->completeness, 0.75, 1e-7);
  EXPECT_NEAR(m->precision, 2.0 / 3.0, 1e-12);
  EXPECT_NEAR(m->recall, 0.5, 1e-12);
  EXPECT_NEAR(m->f1, 2.0 * (2.0 / 3.0) * 0.5 / (2.0 / 3.0 + 0.5), 1e-12);
}

TEST(ReconstructionMetrics, ThresholdIsFiveCentimetresAndStrict) {
  const std::vector<Eigen::Vector3f> gt = {{0, 0, 0}};
  EXPECT_DOUBLE_EQ(EvaluateReconstruction(std::vector<Eigen::Vector3f>{{0.04F, 0, 0}}, gt)->precision, 1.0);
  EXPECT_DOUBLE_EQ(EvaluateReconstruction(std::vector<Eigen::Vector3f>{{0.06F, 0, 0}}, gt)->precision, 0.0);
}

TEST(ReconstructionMetrics, EmptyCloudsAreRejected) {
  const std::vector<Eigen::Vector3f> one = {{0, 0, 0}};
  const auto a = EvaluateReconstruction({}, one);
  ASSERT_FALSE(a.ok());
  EXPECT_EQ(a.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(a.status().message().find("predicted"), std::string::npos);
  const auto b = EvaluateReconstruction(one, {});
  ASSERT_FALSE(b.ok());
  EXPECT_NE(b.status().message().find("ground-truth"), std::string::npos);
}

}  // namespace
}  // namespace sgalign
