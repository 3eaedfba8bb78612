// Jobs between the API (sgalign.v1) and the service's own types: job options to the pipeline's
// option structs (with the service defaults and range checks), pipeline results to result
// messages, JobRecord to sgalign.v1.Job.
//
// Pure functions; thread-safe.
#pragma once

#include <string>
#include <vector>

#include "service/job_record.h"
#include "sgalign/core/status.h"
#include "sgalign/pipeline/change_detection.h"
#include "sgalign/pipeline/localization.h"
#include "sgalign/pipeline/mosaic_map.h"
#include "sgalign/pipeline/pipeline.h"
#include "sgalign/v1/sgalign.pb.h"

namespace sgalign::service {

// INVALID_ARGUMENT naming the option when a value is out of range:
// top_k 1..50, overlap_threshold 0..1, modalities a non-empty subset of P,S,R,A,
// verify_candidates 1..50, verify_threshold and consistency_threshold (0, 10] m,
// min_consistent 1..1000, min_similarity -1..1, min_coverage 0..1, known verification_model /
// assignment enum values, inlier_threshold > 0 (<= 10 m), confidence in (0, 1), min_fitness 0..1.
StatusOr<AlignOptions> AlignOptionsFromProto(const v1::AlignOptions& proto);
StatusOr<RegisterOptions> RegisterOptionsFromProto(const v1::RegisterOptions& proto);
// origin_index is checked against num_scenes; method, screening (top_k 0..100, min_score >= 0)
// and pose_graph (model, max_translation_residual (0, 100] m, max_rotation_residual_deg
// (0, 180]) as documented in the proto; UNSPECIFIED method = GLOBAL.
StatusOr<MosaicOptions> MosaicOptionsFromProto(const v1::MosaicOptions& proto, int num_scenes);

// Change detection: registration as RegisterOptionsFromProto; the thresholds in the ranges of
// ValidateChangeDetectionConfig (change_detection.h), each named in the error.
StatusOr<ChangeDetectionOptions> ChangeDetectionOptionsFromProto(
    const v1::ChangeDetectionOptions& proto);
void ChangesResultToProto(const ChangeDetectionResult& result, v1::ChangesResult* out);

void NodeMatchesToProto(const std::vector<NodeMatch>& matches,
                        google::protobuf::RepeatedPtrField<v1::NodeMatch>* out);
void AlignResultToProto(const AlignResult& result, v1::AlignResult* out);
void OverlapResultToProto(const AlignResult& result, float threshold, v1::OverlapResult* out);
void RegistrationResultToProto(const RegistrationResult& result, v1::RegistrationResult* out);
RegistrationResult RegistrationResultFromProto(const v1::RegistrationResult& proto);
void TransformToProto(const Eigen::Matrix4f& m, v1::Transform* out);
// INVALID_ARGUMENT unless 16 finite values.
StatusOr<Eigen::Matrix4f> TransformFromProto(const v1::Transform& proto);
void MosaicResultToProto(const MosaicResult& result, const std::vector<std::string>& scene_refs,
                         v1::MosaicResult* out);

// Localisation (docs/localization.md). The options: registration as RegisterOptionsFromProto,
// top_k 1..50, fuse_distance (0, 10] m (mosaic maps), refine_on_map.
struct LocalizeJobOptions {
  LocalizeOptions localize;
  MosaicMapConfig map;
};
StatusOr<LocalizeJobOptions> LocalizeOptionsFromProto(const v1::LocalizeOptions& proto);
// What a mosaic map is built from: a mosaic job's scenes (by ref), its poses and the edges it
// kept. INVALID_ARGUMENT when the record is not a mosaic job, FAILED_PRECONDITION when it has not
// succeeded, DATA_LOSS when its stored request or result does not parse or disagree.
struct MosaicMapSource {
  std::vector<std::string> scene_refs;
  std::vector<std::optional<Eigen::Matrix4f>> poses;
  std::vector<MosaicEdge> edges;
};
StatusOr<MosaicMapSource> MosaicMapSourceOf(const JobRecord& mosaic_job);
// `map` (null for a scene map) adds the map objects' sources, with `scene_refs` of the mosaic.
void LocalizeResultToProto(const LocalizationResult& result, const MosaicMap* map,
                           const std::vector<std::string>& scene_refs, v1::LocalizeResult* out);

v1::JobKind JobKindToProto(JobKind kind);
v1::JobState JobStateToProto(JobState state);
// nullopt for UNSPECIFIED (and unknown values).
std::optional<JobKind> JobKindFromProto(v1::JobKind kind);
std::optional<JobState> JobStateFromProto(v1::JobState state);
// The kind of a spec; INVALID_ARGUMENT when none is set.
StatusOr<JobKind> KindOfSpec(const v1::JobSpec& spec);
// The scene refs of a spec whose scenes are all refs (what the store keeps), in input order:
// source then reference, or the mosaic's scenes; a localize job's scan, then its map scene when
// the map is a scene (a mosaic map's scenes are the mosaic job's).
std::vector<std::string> SceneRefsOfSpec(const v1::JobSpec& spec);

// The API view of a record. The record's request must be a serialized JobSpec (for scene_refs);
// the result is included when `include_result` and the job succeeded.
void JobRecordToProto(const JobRecord& record, bool include_result, v1::Job* out);

}  // namespace sgalign::service
