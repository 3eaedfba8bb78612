// Geometric verification of node matches and their one-to-one assignment (method.md section 6):
// the step between the model's similarities and the registration.
//
//  1. Candidates: each source node's `candidates` best reference nodes by similarity.
//  2. VerifyMatchesGeometrically (coarse_alignment.h) on their object centres: a robust 4-DoF
//     (or 6-DoF) fit; success needs `fit.min_consistent` consistent source nodes.
//  3. On success every (source, reference) pair, not only the candidates, is consistent when
//     ||T c_src - c_ref|| < consistency_threshold; its re-scored value is
//     max(0, similarity) * (1 - (residual / consistency_threshold)^2). Each source node's reference
//     nodes are re-ranked by similarity + consistency_bonus * (1 - (residual / threshold)^2), the
//     bonus for consistent pairs only: a look-alike the model ranked first loses to the true
//     counterpart when only the latter's centre agrees, while a clear similarity winner whose
//     centre moved with the part of it each scene sees (beyond the threshold) keeps its place.
//  4. Assignment (assignment.h) on the similarities, with inconsistent pairs forbidden when
//     verified and pairs not above `min_similarity` left in the dustbin. kTopK takes each source
//     node's first ranked candidate (not one-to-one).
// When verification is off or fails, the ranking is by similarity and the assignment runs on
// the plain similarities (verified = false, failure_reason set when it failed).
//
// Rows and columns are the scenes' SceneFeatures rows. Errors: sizes that do not agree, or an
// invalid configuration, are INVALID_ARGUMENT. Pure function; thread-safe.
#pragma once

#include <optional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "sgalign/core/status.h"
#include "sgalign/geometry/coarse_alignment.h"
#include "sgalign/matching/assignment.h"
#include "sgalign/matching/assignment_kind.h"
#include "sgalign/preprocess/scene_features.h"

namespace sgalign {

struct MatchVerificationConfig {
  bool verify = true;
  int candidates = 5;  // per source node, >= 1
  VerificationConfig fit;
  float consistency_threshold = 0.3F;  // metres, step 3 (> 0)
  // Step 3 for objects seen in part: the pair's threshold grows by size_factor times the larger
  // of the two objects' radii (ObjectRadii), as the centre of a partial view moves with the part
  // seen (up to about the object's radius). 0 = a fixed threshold.
  float size_factor = 2.F;
  // Step 3's ranking bonus (cosine units, >= 0). A consistent-first order (an unbounded bonus)
  // puts true counterparts of partial objects behind consistent look-alikes. These defaults are
  // the layer's own; what the service uses comes from AlignOptions (pipeline.h, translated by
  // pipeline/options.h), whose values are chosen on the validation split by `sgalign tune`.
  float consistency_bonus = 0.1F;
  AssignmentKind assignment = AssignmentKind::kHungarian;
  float min_similarity = 0.4F;
  // Set: step 2 is skipped and this transform (source -> reference) is taken as verified, e.g.
  // a pose the pose search refined on the points (pipeline/pose_search.h).
  std::optional<Eigen::Matrix4f> known_transform;
};

struct RankedCandidate {
  int ref_row = 0;
  float score = 0.F;     // similarity
  float rescored = 0.F;  // consistency-weighted similarity (0 when not consistent)
  bool consistent = false;
  float agreement = 0.F;  // 1 - (residual / threshold)^2 when consistent, else 0
};

struct VerifiedMatching {
  bool verified = false;
  std::string failure_reason;                               // verification ran and failed
  Eigen::Matrix4f transform = Eigen::Matrix4f::Identity();  // source -> reference when verified
  int consistent_sources = 0;
  // Per source row: every reference row, best first (by the bonus-weighted value of step 3 when
  // verified, else by similarity).
  std::vector<std::vector<RankedCandidate>> ranking;
  std::vector<AssignedPair> assignment;     // ascending by source row
  std::vector<char> assignment_consistent;  // per assigned pair
  std::vector<int> unmatched_src_rows;
  std::vector<int> unmatched_ref_rows;
};

// Each object's radius: the largest distance of its sampled points (SceneFeatures::points) from
// its centre (object_centres); 0 when the features hold no centres.
std::vector<float> ObjectRadii(const SceneFeatures& features);

// Steps 1-3: verification and ranking, no assignment (empty). similarities: n_src x n_ref;
// centres: n_src x 3 and n_ref x 3, each scene in its own frame (unused when verify is off);
// radii: per object (ObjectRadii), or empty when size_factor is 0.
StatusOr<VerifiedMatching> VerifyNodeMatches(const RowMatrixXf& similarities,
                                             const RowPoints& src_centres,
                                             const RowPoints& ref_centres,
                                             const MatchVerificationConfig& config,
                                             std::span<const float> src_radii = {},
                                             std::span<const float> ref_radii = {});
// Step 4 on a verification's result (replaces its assignment and unmatched rows).
void AssignNodeMatches(const RowMatrixXf& similarities, AssignmentKind kind, float min_similarity,
                       VerifiedMatching* matching);
// Both steps.
StatusOr<VerifiedMatching> VerifyAndAssign(const RowMatrixXf& similarities,
                                           const RowPoints& src_centres,
                                           const RowPoints& ref_centres,
                                           const MatchVerificationConfig& config,
                                           std::span<const float> src_radii = {},
                                           std::span<const float> ref_radii = {});

// The overlap decision from a verification and its assignment: verified, at least
// min_consistent consistent assigned pairs (similar enough and consistent with the transform),
// and coverage = consistent assigned pairs / min(n_src, n_ref) above min_coverage. Any two
// rooms of similar furniture let the fit find 3-5 consistent centres, so the count of pairs
// that survive the one-to-one assignment, not the fit's support, is what separates overlapping
// from non-overlapping pairs (docs/geometry.md).
int ConsistentAssigned(const VerifiedMatching& matching);  // 0 when not verified
float VerifiedCoverage(const VerifiedMatching& matching, int n_src, int n_ref);
bool VerifiedOverlap(const VerifiedMatching& matching, int n_src, int n_ref, int min_consistent,
                     float min_coverage);

}  // namespace sgalign
