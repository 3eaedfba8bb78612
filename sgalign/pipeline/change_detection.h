// Change detection (method.md section 6): a rescan of a known room against its reference scan.
// Every object ends up in one class: unchanged, moved (with its motion), removed, added or
// relabelled. What a JOB_KIND_CHANGES job runs and what `sgalign eval --tasks changes` measures.
//
//   ChangeDetectionOptions options;  // the service defaults
//   SGALIGN_ASSIGN_OR_RETURN(ChangeDetectionResult r,
//                            DetectChanges(pipeline, reference, rescan, options));
//   for (const ObjectChange& c : r.objects) ...
//
// Method, in two steps:
//  1. Alignment. The rescan is in its own frame: the pipeline registers it to the reference
//     (AlignmentPipeline::Register, node matching then the object-level fit), which gives the
//     rescan -> reference transform T; its Align with a wide top-K gives the model's similarity
//     of every (rescan object, reference object) pair, used to gate the moved candidates.
//  2. Classification (ClassifyObjectChanges, no model: value in, value out). Each rescan object's
//     points are moved by T; the agreement of two objects is min of PointAgreement both ways
//     (object_icp.h: the mean of max(0, 1 - d^2 / tau^2) over one object's points, d to the other
//     object's nearest point), so a small thing standing on a table agrees with neither.
//     a. In place: the one-to-one assignment (Hungarian) of the pairs whose agreement under T is
//        at least `in_place_min_agreement`; T is refined by object-level ICP over those pairs and
//        the assignment made again (`refine_rounds` times): the registration's residual error
//        moves every object alike, a moved object moves alone. Each such pair is refined by
//        object-level ICP (RefineObjectIcp, point-to-plane, from T); when the refinement raises the
//        agreement by at least `moved_min_gain` and moves the object's centre by at least
//        `min_motion_translation` or turns it by at least `min_motion_rotation_deg`, it is moved
//        (a small shift); else unchanged (same label) or relabelled (another label).
//     b. Moved: among the objects left over, the pairs with the same label or a model similarity
//        of at least `moved_min_similarity`, whose centres lie within `max_motion` of each other
//        (under T) and whose sizes agree within `max_size_ratio`, are fitted by object-level ICP
//        from each of `yaw_starts` turns about the centre (the centres put on each other); the
//        best fit's agreement must reach `moved_min_agreement`. The one-to-one assignment of
//        those pairs (by agreement) are the moved objects.
//     c. What is left: reference objects are removed, rescan objects are added.
//  Objects without points cannot be placed and end up removed / added; a scene that is a graph
//  only (no object has points) is FAILED_PRECONDITION.
//
// A motion is the object's in the reference frame, from where it was to where it is (as
// 3RScan.json's "rigid" entries): rescan points p map to T p = M q for the reference points q.
//
// Failure: INVALID_ARGUMENT for an invalid config, the pipeline's errors as they are. When the
// registration fails (RegistrationResult::success false) the result has no objects and
// `registered` is false: without a frame nothing can be said about any object.
// Thread-safety: pure functions of their inputs (the pipeline is thread-safe).
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>

#include "sgalign/core/scene_graph.h"
#include "sgalign/core/status.h"
#include "sgalign/geometry/registration_result.h"
#include "sgalign/pipeline/pipeline.h"

namespace sgalign {

enum class ChangeClass { kUnchanged, kMoved, kRemoved, kAdded, kRelabelled };
inline constexpr ChangeClass kChangeClasses[] = {ChangeClass::kUnchanged, ChangeClass::kMoved,
                                                 ChangeClass::kRemoved, ChangeClass::kAdded,
                                                 ChangeClass::kRelabelled};

// "unchanged", "moved", "removed", "added", "relabelled".
std::string_view ChangeClassName(ChangeClass c);

// The thresholds of the classification, chosen on the validation split (docs/change-detection.md,
// `sgalign eval --tasks changes --changes-grid`). Distances in metres.
struct ChangeDetectionConfig {
  float agreement_tau = 0.05F;           // PointAgreement's truncation, (0, 1]
  float in_place_min_agreement = 0.5F;   // step a, (0, 1]
  float moved_min_gain = 0.05F;          // step a: agreement gained by a small shift, [0, 1]
  float min_motion_translation = 0.05F;  // step a: the centre's displacement, >= 0
  float min_motion_rotation_deg = 10.F;  // step a: the turn, >= 0
  float moved_min_agreement = 0.6F;      // step b, (0, 1]
  float moved_min_similarity = 0.5F;     // step b: the model's gate for pairs of other labels
  float max_motion = 3.F;                // step b: the farthest a centre is searched, > 0
  float max_size_ratio = 2.F;            // step b: larger / smaller bounding-box diagonal, >= 1
  int yaw_starts = 8;                    // step b: turns tried, 1..36
  float voxel_size = 0.03F;
  // Step a is repeated this many times after refining the transform on the objects in place
  // (object-level ICP over all in-place pairs), 0..5.
  int refine_rounds = 2;  // the query points are downsampled to this, >= 0
};
Status ValidateChangeDetectionConfig(const ChangeDetectionConfig& config);

struct ChangeDetectionOptions {
  RegisterOptions registration;  // the rescan -> reference registration (step 1)
  ChangeDetectionConfig config;
};

// One object's class. Ids of the reference and the rescan scene graph; each unset where the
// class has no such object (removed: no rescan object, added: no reference object).
struct ObjectChange {
  ChangeClass change = ChangeClass::kUnchanged;
  std::optional<std::int32_t> reference_id;
  std::optional<std::int32_t> rescan_id;
  std::string reference_label;  // set when reference_id is
  std::string rescan_label;     // set when rescan_id is
  // Moved: the motion in the reference frame, from where it was to where it is (else identity);
  // its displacement of the reference object's centre (m) and its turn (degrees).
  Eigen::Matrix4f motion = Eigen::Matrix4f::Identity();
  float motion_translation = 0.F;
  float motion_rotation_deg = 0.F;
  float agreement = 0.F;   // matched pairs: the agreement the class rests on (after ICP if moved)
  float similarity = 0.F;  // matched pairs: the model's cosine similarity (0 when unknown)
};

struct ChangeCounts {
  int unchanged = 0, moved = 0, removed = 0, added = 0, relabelled = 0;
  int Of(ChangeClass c) const;
};

struct ChangeDetectionResult {
  bool registered = false;
  RegistrationResult registration;  // rescan -> reference, step 1
  // The transform the classification used: the registration's, refined on the objects in place.
  Eigen::Matrix4f transform = Eigen::Matrix4f::Identity();
  // Reference objects first (ascending id: unchanged, moved, relabelled or removed), then the
  // added rescan objects (ascending id).
  std::vector<ObjectChange> objects;
  ChangeCounts counts;
  double register_ms = 0.0;  // step 1
  double classify_ms = 0.0;  // step 2
};

// The model's similarity of (rescan object id, reference object id), when known.
using ObjectSimilarity = std::function<std::optional<float>(std::int32_t, std::int32_t)>;

// Step 2 on its own (for tests and for callers that have a transform): every object of both
// scenes classified under `rescan_to_reference`. `similarity` may be empty (then only pairs of
// the same label are moved candidates). The result's registration fields are left empty.
StatusOr<ChangeDetectionResult> ClassifyObjectChanges(const SceneGraph& reference,
                                                      const SceneGraph& rescan,
                                                      const Eigen::Matrix4f& rescan_to_reference,
                                                      const ObjectSimilarity& similarity,
                                                      const ChangeDetectionConfig& config);

// Step 1: the rescan registered to the reference, and the model's similarities of the pairs
// its plain ranking with top-K 50 holds (every pair of scenes of up to 50 objects).
struct RescanAlignment {
  RegistrationResult registration;                       // rescan -> reference
  std::unordered_map<std::int64_t, float> similarities;  // SimilarityKey(rescan id, ref id)
  double elapsed_ms = 0.0;
  std::optional<float> Similarity(std::int32_t rescan_id, std::int32_t reference_id) const;
};
std::int64_t SimilarityKey(std::int32_t rescan_id, std::int32_t reference_id);
StatusOr<RescanAlignment> AlignRescan(const AlignmentPipeline& pipeline,
                                      const SceneGraph& reference, const SceneGraph& rescan,
                                      const RegisterOptions& options);

// Step 2 after step 1: ClassifyObjectChanges under the registration when it succeeded, else a
// result with registered = false and no objects.
StatusOr<ChangeDetectionResult> ClassifyAlignedRescan(const SceneGraph& reference,
                                                      const SceneGraph& rescan,
                                                      const RescanAlignment& alignment,
                                                      const ChangeDetectionConfig& config);

// Steps 1 and 2.
StatusOr<ChangeDetectionResult> DetectChanges(const AlignmentPipeline& pipeline,
                                              const SceneGraph& reference, const SceneGraph& rescan,
                                              const ChangeDetectionOptions& options);

}  // namespace sgalign
