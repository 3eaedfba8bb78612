// The API's options (pipeline.h) turned into the configurations of the layers that run them:
// node-match verification and assignment (match_verification.h), registration (registration.h),
// and the object pairs a registration takes from an alignment. They live here, the one place
// that knows both the API and the layers, so that matching and geometry never include an API
// type. The pipeline, the evaluation and the offline tools all call them, so each runs a request
// exactly as the service does.
//
// Pure functions; thread-safe.
#pragma once

#include <cstdint>
#include <string_view>
#include <utility>
#include <vector>

#include "sgalign/core/status.h"
#include "sgalign/geometry/registration.h"
#include "sgalign/matching/assignment_kind.h"
#include "sgalign/matching/match_verification.h"
#include "sgalign/pipeline/pipeline.h"

namespace sgalign {

// The configuration an AlignOptions asks for (INVALID_ARGUMENT naming a bad field). The API's
// VerificationModel becomes the geometry's CoarseModel here.
StatusOr<MatchVerificationConfig> MatchVerificationConfigFromOptions(const AlignOptions& options);

// The defaults with the service's per-request options applied (inlier threshold, confidence,
// ICP on/off). The method (node matches vs full cloud) is the caller's choice of function.
RegistrationConfig RegistrationConfigFromOptions(const RegisterOptions& options);

// RegisterOptions' min_fitness and final-fit settings (fit_icp, fit_*_samples) in range, else
// INVALID_ARGUMENT naming the field.
Status ValidateRegisterOptions(const RegisterOptions& options);

// The final fit's config (RegisterFromPose) from RegisterOptions' fit_* fields and min_fitness.
PoseFitConfig PoseFitConfigFromOptions(const RegisterOptions& options);

// The (source id, reference id) pairs a registration uses from an alignment. Verified: the
// consistent pairs of the assignment (kMutualNearest, kHungarian) or the consistent ones among
// each source node's top_k candidates (kTopK). Not verified: every source node's top_k
// candidates (the paper's path). Pairs in source order, each once.
std::vector<std::pair<std::int32_t, std::int32_t>> RegistrationObjectPairs(
    const AlignResult& aligned, AssignmentKind assignment, int top_k);

// The defaults with the fields a spec names changed: "FIELD=VALUE[:FIELD=VALUE...]", fields of
// PoseSearchConfig by name (e.g. "yaw_steps=12:hypotheses=1"), for the research commands that
// compare settings. INVALID_ARGUMENT for an unknown field, a value that is not a number, or a
// result out of range (ValidatePoseSearchConfig's message).
StatusOr<PoseSearchConfig> ParsePoseSearchSpec(std::string_view spec);

}  // namespace sgalign
