#include "sgalign/pipeline/options.h"

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

namespace sgalign {
namespace {

TEST(MatchVerificationConfigFromOptions, RejectsOutOfRangeOptionsByName) {
  const auto code_and_message = [](AlignOptions o) {
    return MatchVerificationConfigFromOptions(o).status();
  };
  AlignOptions o;
  EXPECT_TRUE(code_and_message(o).ok());
  o.verify_candidates = 0;
  EXPECT_NE(code_and_message(o).message().find("verify_candidates"), std::string::npos);
  o = {};
  o.verify_threshold = -1.F;
  EXPECT_EQ(code_and_message(o).code(), StatusCode::kInvalidArgument);
  o = {};
  o.min_similarity = 2.F;
  EXPECT_NE(code_and_message(o).message().find("min_similarity"), std::string::npos);
  o = {};
  o.min_coverage = 1.5F;
  EXPECT_NE(code_and_message(o).message().find("min_coverage"), std::string::npos);
  o = {};
  o.consistency_bonus = -0.5F;
  EXPECT_NE(code_and_message(o).message().find("consistency_bonus"), std::string::npos);
  o = {};
  o.assignment = static_cast<AssignmentKind>(9);
  EXPECT_NE(code_and_message(o).message().find("assignment"), std::string::npos);
  o = {};
  o.verification_model = VerificationModel::kRigid;
  const auto rigid = MatchVerificationConfigFromOptions(o);
  ASSERT_TRUE(rigid.ok());
  EXPECT_EQ(rigid->fit.model, CoarseModel::kRigid);
}

TEST(RegistrationConfigFromOptions, TakesTheRequestsThresholdConfidenceAndIcp) {
  RegisterOptions o;
  o.inlier_threshold = 0.05F;
  o.confidence = 0.99;
  o.refine_icp = false;
  const RegistrationConfig c = RegistrationConfigFromOptions(o);
  EXPECT_FLOAT_EQ(c.ransac.inlier_threshold, 0.05F);
  EXPECT_DOUBLE_EQ(c.ransac.confidence, 0.99);
  EXPECT_FALSE(c.refine_icp);
  EXPECT_TRUE(ValidateRegistrationConfig(c).ok());
}

// Two source nodes with two candidates each; the first candidate of node 1 and the second of
// node 2 are consistent with the verified transform, and the assignment keeps (1, 10) and
// (2, 21), the latter inconsistent.
AlignResult TwoNodeAlignment(bool verified) {
  AlignResult a;
  a.verified = verified;
  a.matches = {{1, {{10, 0.9F, true}, {11, 0.5F, false}}, false},
               {2, {{20, 0.8F, false}, {21, 0.7F, true}}, false}};
  a.assignment = {{1, 10, 0.9F, true}, {2, 21, 0.7F, false}};
  return a;
}

using Pairs = std::vector<std::pair<std::int32_t, std::int32_t>>;

TEST(RegistrationObjectPairs, UnverifiedTakesEveryTopKCandidate) {
  EXPECT_EQ(RegistrationObjectPairs(TwoNodeAlignment(false), AssignmentKind::kHungarian, 2),
            (Pairs{{1, 10}, {1, 11}, {2, 20}, {2, 21}}));
  EXPECT_EQ(RegistrationObjectPairs(TwoNodeAlignment(false), AssignmentKind::kTopK, 1),
            (Pairs{{1, 10}, {2, 20}}));
}

TEST(RegistrationObjectPairs, VerifiedTakesTheConsistentAssignedPairs) {
  EXPECT_EQ(RegistrationObjectPairs(TwoNodeAlignment(true), AssignmentKind::kHungarian, 2),
            (Pairs{{1, 10}}));
}

TEST(RegistrationObjectPairs, VerifiedTopKTakesTheConsistentCandidates) {
  EXPECT_EQ(RegistrationObjectPairs(TwoNodeAlignment(true), AssignmentKind::kTopK, 2),
            (Pairs{{1, 10}, {2, 21}}));
  EXPECT_EQ(RegistrationObjectPairs(TwoNodeAlignment(true), AssignmentKind::kTopK, 1),
            (Pairs{{1, 10}}));
}

TEST(ParsePoseSearchSpec, ChangesTheNamedFieldsAndRefusesWhatIsNotASetting) {
  auto c = ParsePoseSearchSpec(
      "hypotheses=3:max_tilt=0:fine_distance=0.05:yaw_steps=12:screening_stride=1");
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  EXPECT_EQ(c->hypotheses, 3);
  EXPECT_EQ(c->yaw_steps, 12);
  EXPECT_EQ(c->screening_stride, 1);
  EXPECT_FLOAT_EQ(c->max_tilt, 0.F);
  EXPECT_FLOAT_EQ(c->fine_distance, 0.05F);
  EXPECT_EQ(c->points_per_object, PoseSearchConfig{}.points_per_object);  // the others: defaults
  auto empty = ParsePoseSearchSpec("");
  ASSERT_TRUE(empty.ok());
  EXPECT_EQ(empty->hypotheses, PoseSearchConfig{}.hypotheses);
  for (const char* bad :
       {"hypotheses", "turns=2", "rounds=x", "rounds=", "hypotheses=0", "max_tilt=nan",
        "max_tilt=3", "rounds=5", "frame_weight=1", "yaw_steps=0", "screening_stride=0"}) {
    EXPECT_EQ(ParsePoseSearchSpec(bad).status().code(), StatusCode::kInvalidArgument) << bad;
  }
}

}  // namespace
}  // namespace sgalign
