#include "service/api/job_codec.h"

#include <string>

#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

namespace sgalign::service {
namespace {

TEST(JobCodec, UnsetVerificationOptionsGiveThePipelineDefaults) {
  const auto o = AlignOptionsFromProto(v1::AlignOptions());
  ASSERT_TRUE(o.ok()) << o.status().ToString();
  const AlignOptions defaults;
  EXPECT_TRUE(o->verify);
  EXPECT_EQ(o->verification_model, VerificationModel::kYawTranslation);
  EXPECT_EQ(o->assignment, AssignmentKind::kHungarian);
  EXPECT_EQ(o->verify_candidates, defaults.verify_candidates);
  EXPECT_FLOAT_EQ(o->verify_threshold, defaults.verify_threshold);
  EXPECT_EQ(o->min_consistent, defaults.min_consistent);
  EXPECT_EQ(o->min_similarity.has_value(), defaults.min_similarity.has_value());
  EXPECT_FLOAT_EQ(o->min_coverage, defaults.min_coverage);
  EXPECT_FLOAT_EQ(o->consistency_bonus, defaults.consistency_bonus);
  EXPECT_TRUE(o->refine);
}

TEST(JobCodec, VerificationOptionsAreRead) {
  v1::AlignOptions p;
  p.set_verify(false);
  p.set_verification_model(v1::VERIFICATION_MODEL_RIGID);
  p.set_verify_candidates(8);
  p.set_verify_threshold(0.4F);
  p.set_min_consistent(4);
  p.set_assignment(v1::ASSIGNMENT_KIND_TOP_K);
  p.set_min_similarity(-0.2F);
  p.set_min_coverage(0.35F);
  p.set_consistency_bonus(0.25F);
  p.set_refine(false);
  const auto o = AlignOptionsFromProto(p);
  ASSERT_TRUE(o.ok()) << o.status().ToString();
  EXPECT_FALSE(o->verify);
  EXPECT_EQ(o->verification_model, VerificationModel::kRigid);
  EXPECT_EQ(o->verify_candidates, 8);
  EXPECT_FLOAT_EQ(o->verify_threshold, 0.4F);
  EXPECT_EQ(o->min_consistent, 4);
  EXPECT_EQ(o->assignment, AssignmentKind::kTopK);
  EXPECT_FLOAT_EQ(o->min_similarity.value_or(0.F), -0.2F);
  EXPECT_FLOAT_EQ(o->min_coverage, 0.35F);
  EXPECT_FLOAT_EQ(o->consistency_bonus, 0.25F);
  EXPECT_FALSE(o->refine);
  p.set_assignment(v1::ASSIGNMENT_KIND_MUTUAL_NEAREST);
  EXPECT_EQ(AlignOptionsFromProto(p)->assignment, AssignmentKind::kMutualNearest);
}

// Each bad value is INVALID_ARGUMENT, and the message names the option.
void ExpectRejected(const v1::AlignOptions& p, const std::string& field) {
  const auto o = AlignOptionsFromProto(p);
  ASSERT_FALSE(o.ok()) << field;
  EXPECT_EQ(o.status().code(), StatusCode::kInvalidArgument) << field;
  EXPECT_NE(o.status().message().find(field), std::string::npos) << o.status().message();
}

TEST(JobCodec, OutOfRangeVerificationOptionsAreInvalidArgument) {
  v1::AlignOptions p;
  p.set_verify_candidates(0);
  ExpectRejected(p, "verify_candidates");
  p = {};
  p.set_verify_candidates(51);
  ExpectRejected(p, "verify_candidates");
  p = {};
  p.set_verify_threshold(0.F);
  ExpectRejected(p, "verify_threshold");
  p = {};
  p.set_verify_threshold(std::numeric_limits<float>::quiet_NaN());
  ExpectRejected(p, "verify_threshold");
  p = {};
  p.set_min_consistent(0);
  ExpectRejected(p, "min_consistent");
  p = {};
  p.set_min_similarity(1.5F);
  ExpectRejected(p, "min_similarity");
  p = {};
  p.set_min_coverage(-0.1F);
  ExpectRejected(p, "min_coverage");
  p = {};
  p.set_consistency_bonus(-0.1F);
  ExpectRejected(p, "consistency_bonus");
  p = {};
  p.set_consistency_bonus(std::numeric_limits<float>::infinity());
  ExpectRejected(p, "consistency_bonus");
  p = {};
  p.set_assignment(static_cast<v1::AssignmentKind>(17));
  ExpectRejected(p, "assignment");
  p = {};
  p.set_verification_model(static_cast<v1::VerificationModel>(9));
  ExpectRejected(p, "verification_model");
  v1::RegisterOptions r;
  r.set_min_fitness(-0.1F);
  EXPECT_EQ(RegisterOptionsFromProto(r).status().code(), StatusCode::kInvalidArgument);
  r = {};
  r.set_min_fitness(std::numeric_limits<float>::infinity());
  EXPECT_EQ(RegisterOptionsFromProto(r).status().code(), StatusCode::kInvalidArgument);
  r = {};
  r.set_min_fitness(0.5F);
  r.mutable_align()->set_shared_frame(true);
  const auto ok = RegisterOptionsFromProto(r);
  ASSERT_TRUE(ok.ok());
  EXPECT_FLOAT_EQ(ok->min_fitness, 0.5F);
  EXPECT_TRUE(ok->align.shared_frame);
  EXPECT_FALSE(ok->full_cloud_fallback);  // unset: off
  r.set_full_cloud_fallback(true);
  const auto on = RegisterOptionsFromProto(r);
  ASSERT_TRUE(on.ok());
  EXPECT_TRUE(on->full_cloud_fallback);
}

AlignResult VerifiedResult() {
  AlignResult r;
  r.matches.push_back({7, {{3, 0.8F, true}, {4, 0.9F, false}}, false});
  r.alignment_score = 0.5F;
  r.overlapping = true;
  r.overlapping_by_score = true;
  r.assignment = {{7, 3, 0.8F, true}, {8, 5, 0.6F, true}};
  r.unmatched_source = {9};
  r.unmatched_reference = {4, 6};
  r.verification_attempted = true;
  r.verified = true;
  r.coarse_transform(0, 3) = 2.5F;
  r.consistent_sources = 2;
  r.min_similarity = 0.6F;
  r.coverage = 2.F / 3.F;
  r.verify_ms = 1.5;
  r.refined = true;
  r.refine_ms = 12.5;
  return r;
}

TEST(JobCodec, AlignResultCarriesAssignmentUnmatchedIdsAndVerification) {
  v1::AlignResult p;
  AlignResultToProto(VerifiedResult(), &p);
  ASSERT_EQ(p.matches_size(), 1);
  ASSERT_EQ(p.matches(0).candidates_size(), 2);
  EXPECT_TRUE(p.matches(0).candidates(0).consistent());
  EXPECT_FALSE(p.matches(0).candidates(1).consistent());
  ASSERT_EQ(p.assignment_size(), 2);
  EXPECT_EQ(p.assignment(1).src_id(), 8);
  EXPECT_EQ(p.assignment(1).ref_id(), 5);
  EXPECT_FLOAT_EQ(p.assignment(1).score(), 0.6F);
  EXPECT_TRUE(p.assignment(1).consistent());
  EXPECT_EQ(std::vector<int>(p.unmatched_source().begin(), p.unmatched_source().end()),
            std::vector<int>{9});
  EXPECT_EQ(std::vector<int>(p.unmatched_reference().begin(), p.unmatched_reference().end()),
            (std::vector<int>{4, 6}));
  EXPECT_TRUE(p.verification().attempted());
  EXPECT_TRUE(p.verification().verified());
  EXPECT_EQ(p.verification().consistent_sources(), 2);
  EXPECT_NEAR(p.verification().coverage(), 2.F / 3.F, 1e-6F);
  EXPECT_FLOAT_EQ(p.verification().min_similarity(), 0.6F);
  const auto coarse = TransformFromProto(p.verification().coarse_transform());
  ASSERT_TRUE(coarse.ok());
  EXPECT_FLOAT_EQ((*coarse)(0, 3), 2.5F);
  EXPECT_DOUBLE_EQ(p.verification().verify_ms(), 1.5);
  EXPECT_TRUE(p.verification().refined());
  EXPECT_DOUBLE_EQ(p.verification().refine_ms(), 12.5);
  EXPECT_TRUE(p.overlapping_by_score());
  // The REST gateway's JSON mapping names the new fields in lowerCamelCase.
  std::string json;
  ASSERT_TRUE(google::protobuf::util::MessageToJsonString(p, &json).ok());
  EXPECT_NE(json.find("\"unmatchedReference\""), std::string::npos) << json;
  EXPECT_NE(json.find("\"consistentSources\""), std::string::npos) << json;
}

TEST(JobCodec, OverlapResultCarriesTheVerifiedDecision) {
  AlignResult r = VerifiedResult();
  r.overlapping_by_score = false;
  v1::OverlapResult p;
  OverlapResultToProto(r, 0.4F, &p);
  EXPECT_TRUE(p.overlapping());
  EXPECT_FALSE(p.overlapping_by_score());
  EXPECT_FLOAT_EQ(p.threshold(), 0.4F);
  EXPECT_TRUE(p.verification().verified());
  EXPECT_EQ(p.assignment_size(), 2);
  EXPECT_EQ(p.unmatched_reference_size(), 2);
}

TEST(JobCodec, RegistrationResultRoundTripKeepsVerificationAndSeed) {
  RegistrationResult r;
  r.success = true;
  r.verified = true;
  r.coarse_transform(1, 3) = -1.F;
  r.seed = RegistrationSeed::kUnverifiedFit;
  r.matches_used.push_back({7, {{3, 0.8F, true}}, false});
  v1::RegistrationResult p;
  RegistrationResultToProto(r, &p);
  EXPECT_EQ(p.seed(), "unverified_fit");
  EXPECT_TRUE(p.verified());
  const RegistrationResult back = RegistrationResultFromProto(p);
  EXPECT_TRUE(back.verified);
  EXPECT_EQ(back.seed, RegistrationSeed::kUnverifiedFit);
  EXPECT_FLOAT_EQ(back.coarse_transform(1, 3), -1.F);
  ASSERT_EQ(back.matches_used.size(), 1U);
  EXPECT_TRUE(back.matches_used[0].candidates[0].consistent);
  r.seed = RegistrationSeed::kPoseIcp;
  RegistrationResultToProto(r, &p);
  EXPECT_EQ(p.seed(), "pose_icp");
  EXPECT_EQ(RegistrationResultFromProto(p).seed, RegistrationSeed::kPoseIcp);
  for (const RegistrationSeed seed : {RegistrationSeed::kPoseIcp, RegistrationSeed::kUnverifiedFit,
                                      RegistrationSeed::kFullCloud}) {
    r.seed = seed;
    RegistrationResultToProto(r, &p);
    EXPECT_EQ(RegistrationResultFromProto(p).seed, seed) << p.seed();
  }
  r.seed = RegistrationSeed::kFullCloud;
  RegistrationResultToProto(r, &p);
  EXPECT_EQ(p.seed(), "full_cloud");
}

}  // namespace
}  // namespace sgalign::service
