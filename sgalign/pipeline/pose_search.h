// The pose search: one hypothesis-and-verify loop for the matches and the pose of a pair
// (docs/geometry.md, "One pair, step by step").
//
//  1. Hypotheses. Starts: the verified centre fit of the first pass (match_verification.h; the
//     scenes' own frames where the first pass did not verify: its check on the model's matches
//     alone is a hypothesis source here, not a gate), up
//     to hypotheses - 1 alternatives (the centre fit again on the similarities without the
//     candidates the poses before it explain), each of these also turned about gravity in steps
//     of 10 degrees (with the translation most candidate centres vote for: an indoor room's
//     shell fits itself turned by 90 or 180 degrees, and where it outweighs the furniture the
//     centre fit takes a turned pose). Every start is screened without the model (the
//     assignment on the first pass's similarities, ICP, the score of step 3), and the
//     `hypotheses` best go on. When the request says the scenes share a frame, the identity is
//     tried first and judged as given (ICP would only move an exact frame off by the bias of
//     partial views): where the points bear it out (two of its consistent assigned pairs lie on
//     each other) it is the answer, and the starts above are tried only where they
//     do not, the frame then one hypothesis among them (validation, same frame, predicted
//     graphs: letting the score choose among the identity and the screened starts kept another
//     pose in 29 of 552 pairs, and the ranking lost 0.003 MRR; docs/results-notes.md).
//  2. Each hypothesis alternates assignment and pose until neither changes: the assignment under
//     the pose (similarities under the pose, consistency of the centres with it, one-to-one
//     assignment), then object-level ICP (object_icp.h) on its consistent pairs from the pose.
//     The similarities under a pose come from the caller: the pipeline moves the source by the
//     pose and embeds both scenes with a frame-aware model, which tells look-alikes apart by
//     place.
//  3. Every hypothesis is scored by one function of its assignment and the points, MSAC-style
//     (Torr and Zisserman 2000): over its consistent assigned pairs, the first pass's
//     (pose-free) similarity times the truncated-quadratic agreement of the source object's
//     points with its counterpart's under the pose (PoseScore). The pose-free similarity says
//     whether a pair is the same object, the points whether the pose lays it onto its
//     counterpart; under a wrong pose a frame-aware model still pairs objects by place, but
//     their points do not lie on each other and their pose-free similarity is low.
//  4. The best-scoring hypothesis is the answer; its ranking is re-sorted with the consistency
//     bonus taken from the same point agreement (similarity + bonus * agreement), so a
//     look-alike a metre away earns nothing.
//
// Thread-safety: a pure function; `similarity` is called from the calling thread only.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "sgalign/core/status.h"
#include "sgalign/matching/match_verification.h"
#include "sgalign/pipeline/pose_search_config.h"
#include "sgalign/preprocess/scene_features.h"

namespace sgalign {

// INVALID_ARGUMENT naming the first field out of its range (pose_search_config.h).
Status ValidatePoseSearchConfig(const PoseSearchConfig& config);

// The similarities (n_src x n_ref) with the source moved by a pose (source -> reference).
using SimilarityUnderPose = std::function<StatusOr<RowMatrixXf>(const Eigen::Matrix4f&)>;

struct PoseSearchInput {
  const SceneFeatures& source;  // world-frame features (samples and centres), first-pass rows
  const SceneFeatures& reference;
  const RowMatrixXf& first_pass_similarity;  // n_src x n_ref, pose-free
  const VerifiedMatching& first_pass;        // verified or not
  // The assignment's settings under a pose (consistency, bonus, kind, min_similarity); its
  // fit.min_consistent is the consistent assigned pairs a hypothesis needs.
  const MatchVerificationConfig& verification;
  bool shared_frame = false;  // add the identity as a hypothesis
};

// Where a hypothesis came from.
enum class PoseOrigin { kCentreFit, kAlternative, kTurned, kSharedFrame };
// "centre_fit", "alternative", "turned", "shared_frame"
std::string_view PoseOriginName(PoseOrigin origin);

struct PoseHypothesis {
  PoseOrigin origin = PoseOrigin::kCentreFit;
  Eigen::Matrix4f start = Eigen::Matrix4f::Identity();      // after the screening's ICP
  Eigen::Matrix4f transform = Eigen::Matrix4f::Identity();  // after the alternation
  bool feasible = false;  // its start left enough consistent assigned pairs
  int rounds = 0;         // ICP-assignment alternations run
  int consistent_pairs = 0;
  float score = 0.F;
};

struct PoseSearchResult {
  bool found = false;  // some hypothesis was feasible; else `matching` is empty
  int chosen = -1;     // into hypotheses
  float score = 0.F;
  VerifiedMatching matching;  // under the chosen pose (matching.transform)
  RowMatrixXf similarity;     // the similarities under it, which the matching ranks by
  std::vector<PoseHypothesis> hypotheses;
  // The request's shared frame was borne out by the points and taken as the pose (no starts
  // were screened).
  bool frame_supported = false;
};

// INVALID_ARGUMENT for an invalid config or sizes that disagree; `similarity`'s errors
// otherwise.
StatusOr<PoseSearchResult> SearchPose(const PoseSearchInput& input,
                                      const SimilarityUnderPose& similarity,
                                      const PoseSearchConfig& config);

}  // namespace sgalign
