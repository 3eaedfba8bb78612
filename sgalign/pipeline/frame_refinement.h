// Shared-frame refinement: the second pass of the default alignment.
//
// The pose-invariant model finds the matches and the coarse transform T (source -> reference)
// whatever the two scenes' frames; it cannot see where an object sits in its scene, so it
// confuses look-alikes of one scene (two equal chairs) and the parts of objects a segmentation
// split differently. Once T is verified the source can be put into the reference's frame, where
// the paper-faithful model, which sees world-frame points, tells such objects apart by place.
// The refinement moves the source's world-frame features by T, embeds both scenes with that
// frame-aware model, mixes its similarities with the invariant ones, and verifies again on the
// aligned centres (match_verification.h), the ranking's consistency bonus then judged on the
// points (how much of each source object lies on the candidate's points: point_ranking). That
// is one round; the next polishes on the new
// consistent pairs until they stop changing (FrameRefinementConfig::rounds), and other poses
// the first pass's candidates support are refined too, the result whose consistent pairs the
// invariant model finds most alike kept (alternatives; turned poses as an option, turns), and
// the frame the scans came in is taken as given where it lays the invariant model's pairs onto
// each other about as well as the poses the first pass's candidates give (input_frame), or
// where the frame-aware model finds its pairs there more alike than the kept pose's
// (input_frame_similarity_judge). A pair whose first pass did not verify is not refined (no
// frame to share).
//
// The source's features are moved, not re-computed: its farthest-point samples, centres and
// points move with the motion and the structure rows c_root - c_i turn with it. The moved
// samples are still a farthest-point sample of the moved object (the greedy choice depends on
// distances only), from the start the original points seeded, so pre-processing the moved scene
// would differ only in that start (and by centimetres in the hull barycentres).
//
// Thread-safety: pure functions; the model is shared read-only, the workspace is the caller's.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "sgalign/core/status.h"
#include "sgalign/matching/match_verification.h"
#include "sgalign/matching/node_matching.h"
#include "sgalign/model/sgaligner_model.h"
#include "sgalign/pipeline/frame_refinement_config.h"
#include "sgalign/preprocess/scene_features.h"

namespace sgalign {

// World-frame features of the scene moved by a rigid transform (rotation part orthonormal).
// INVALID_ARGUMENT for features of the invariant frame (they do not move).
StatusOr<SceneFeatures> TransformedWorldFeatures(const SceneFeatures& features,
                                                 const Eigen::Matrix4f& transform);

// INVALID_ARGUMENT for a frame weight outside 0..1, a negative (or not finite) tilt bound,
// rounds below 1, or negative alternatives, turns or supports (input frame's included).
Status ValidateFrameRefinementConfig(const FrameRefinementConfig& config);

struct RefinedMatching {
  PairSimilarity similarity;  // the mixed similarities the refined matching ranks by
  // Ranking and assignment (`verification`'s kind and min_similarity) under the polished
  // transform, which maps the original source into the reference frame. verified = false when
  // the polished transform leaves fewer than verification.fit.min_consistent consistent
  // assigned pairs, or the input frame fewer sources with a consistent candidate (then keep the
  // first pass).
  VerifiedMatching matching;
};

// The first pass's transform polished on the samples of its consistent assigned pairs
// (FrameRefinementConfig); the transform itself with fewer than 3 such pairs.
Eigen::Matrix4f PolishedTransform(const SceneFeatures& src_world, const SceneFeatures& ref_world,
                                  const VerifiedMatching& first_pass,
                                  const FrameRefinementConfig& config);

// Refines a verified first pass (its transform, assignment and consistency). `src_world` and
// `ref_world` are world-frame features of the two scenes with the same rows (object ids, in
// order) as the first pass's, `invariant` its similarities (n_src x n_ref).
// FAILED_PRECONDITION when the sizes disagree or the first pass is not verified; the model's
// errors otherwise.
StatusOr<RefinedMatching> RefineInSharedFrame(
    const model::SgalignerModel& frame_model, const SceneFeatures& src_world,
    const SceneFeatures& ref_world, const RowMatrixXf& invariant,
    const VerifiedMatching& first_pass, model::Modalities modalities,
    const MatchVerificationConfig& verification, const FrameRefinementConfig& config,
    model::EmbeddingWorkspace* workspace);

}  // namespace sgalign
