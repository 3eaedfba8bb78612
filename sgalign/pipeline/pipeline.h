// The alignment pipeline: what a worker runs for each job kind. Start here to see how the
// method's parts (pre-processing, model, node matching, geometry) compose into the answers the
// service returns.
//
// Thread-safety: an AlignmentPipeline may be shared by all worker threads; each call allocates
// its own scratch. The real pipeline caches each scene's pre-processed features by content (an
// internal, mutex-guarded LRU), so a scene used by many jobs is pre-processed once.
//
// Here: the API's options and results and the pipeline interface. The result types of the layers
// live in those layers (NodeMatch: core/node_match.h, RegistrationResult: geometry/
// registration_result.h, MosaicEdge/MosaicResult: geometry/mosaic.h, AssignmentKind:
// matching/assignment_kind.h); options.h turns these options into the layers' configs.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "sgalign/core/node_match.h"
#include "sgalign/core/scene_graph.h"
#include "sgalign/core/status.h"
#include "sgalign/geometry/mosaic.h"
#include "sgalign/geometry/pose_graph.h"
#include "sgalign/geometry/registration.h"
#include "sgalign/geometry/registration_result.h"
#include "sgalign/matching/assignment_kind.h"
#include "sgalign/matching/pair_screening.h"
#include "sgalign/model/encoder_kernels.h"
#include "sgalign/model/model_weights.h"
#include "sgalign/pipeline/pose_search_config.h"

namespace sgalign {

// The motion the geometric verification fits to matched object centres (coarse_alignment.h).
enum class VerificationModel {
  kYawTranslation,  // 4-DoF: yaw about gravity (z) + translation, 2-match samples
  kRigid,           // 6-DoF: any rotation + translation, 3-match samples
};

// The similarity floor of the assignment when AlignOptions::min_similarity is unset.
inline constexpr float kDefaultMinSimilarity = 0.4F;           // variant "sgaligner"
inline constexpr float kInvariantDefaultMinSimilarity = 0.6F;  // variant "sgalign-inv"
inline constexpr float kGraphDefaultMinSimilarity = 0.7F;      // variant "sgalign-graph"
// The floor for a model variant when the options leave it unset.
inline float DefaultMinSimilarity(std::string_view variant) {
  if (variant == model::kInvariantModelVariant) return kInvariantDefaultMinSimilarity;
  if (variant == model::kGraphModelVariant) return kGraphDefaultMinSimilarity;
  return kDefaultMinSimilarity;
}

struct AlignOptions {
  int top_k = 2;  // candidates reported per source node
  // Empty = the service default, or the graph-only model ("sgalign-graph") when a scene of the
  // pair is a graph only (SceneGraph::IsGraphOnly) and the service has it.
  std::string model_variant;
  // The modalities to use, of those the model has (AlignResult::modalities_used says which
  // were): the graph-only model has no P, and without object positions no S either.
  std::string modalities = "P,S,R,A";
  float overlap_threshold = 0.6F;  // on the alignment score xi (method.md section 5)

  // Geometric verification of the node matches (coarse_alignment.h): a robust fit on the
  // object centres of each source node's `verify_candidates` best candidates; every source
  // node's candidates are then re-ranked, with a bonus for those consistent with the fit.
  bool verify = true;
  VerificationModel verification_model = VerificationModel::kYawTranslation;
  int verify_candidates = 5;      // per source node, 1..50
  float verify_threshold = 0.3F;  // metres between a moved source centre and its reference centre
  // After the fit: a (source, reference) pair is consistent with it when the moved source centre
  // lies within this of the reference centre (metres). Wider than verify_threshold: the centre
  // of an object seen in part moves with the part each scene sees.
  float consistency_threshold = 0.3F;
  // ... plus this times the larger of the two objects' radii (0 = a fixed threshold).
  // The thresholds, the bonus, min_coverage and each model's min_similarity are chosen on the
  // validation split by `sgalign tune` (docs/results.md, "How the thresholds were chosen").
  float consistency_size_factor = 2.F;
  // Re-ranking: similarity + this times (1 - (r / threshold)^2) for consistent pairs, 0..10
  // (match_verification.h).
  float consistency_bonus = 0.2F;
  int min_consistent = 3;  // consistent source nodes the fit needs, and the overlap check
  // One-to-one assignment: pairs whose similarity is not above min_similarity stay unmatched
  // (the dustbin), and so do pairs inconsistent with a verified transform.
  AssignmentKind assignment = AssignmentKind::kHungarian;
  // Cosine similarity, -1..1; unset = the model's default chosen on validation (sgalign tune):
  // 0.6 for the invariant variant (its embeddings are less distinct across scenes), 0.4 for
  // the paper-faithful one.
  std::optional<float> min_similarity;
  // Overlap decision when verification is on: verified, at least min_consistent consistent
  // assigned pairs, and coverage = those pairs / min(n_src, n_ref) above this.
  float min_coverage = 0.4F;
  // The pose search (pose_search.h) on a verified pair: pose hypotheses from the object
  // centres, each alternating assignment under the pose and object-level ICP, scored on the
  // points; the best replaces the ranking, assignment and transform. The overlap decision stays
  // the first pass's. Where the server pairs the pose-invariant model with a world-frame one, the
  // similarities under a pose are that model's on the moved source (with its similarity floor
  // when min_similarity is unset).
  bool refine = true;
  // The scenes already share a frame (one device's map, rescans registered to their reference):
  // the identity is the pose wherever the matched objects' points bear it out, and the pose
  // search runs only where they do not. Off by default: the pose is found from the graphs.
  bool shared_frame = false;
};

// One pair of the assignment (object ids) with its similarity.
struct AssignedMatch {
  std::int32_t src_id = 0;
  std::int32_t ref_id = 0;
  float score = 0.F;
  bool consistent = false;  // with the verified coarse transform
};

// What an Align call did on the way to its answer, for the report and for debugging: the first
// pass before the pose search replaced it, and every pose hypothesis the search tried.
struct PoseHypothesisTrace {
  std::string origin;  // "centre_fit", "alternative", "shared_frame"
  Eigen::Matrix4f start = Eigen::Matrix4f::Identity();
  Eigen::Matrix4f transform = Eigen::Matrix4f::Identity();
  bool feasible = false;  // its start left enough consistent assigned pairs
  int rounds = 0;         // ICP-assignment alternations
  int consistent_pairs = 0;
  float score = 0.F;  // the pose score (pose_search.h)
};
struct AlignTrace {
  // Every kept source object's top-K candidates by similarity alone (the paper's ranking).
  std::vector<NodeMatch> similarity_matches;
  // The first pass: the model's similarities, verified on the object centres and assigned.
  std::vector<NodeMatch> first_pass_matches;
  std::vector<AssignedMatch> first_pass_assignment;
  Eigen::Matrix4f first_pass_transform = Eigen::Matrix4f::Identity();
  bool first_pass_verified = false;
  std::vector<PoseHypothesisTrace> hypotheses;  // empty when the search did not run
  int chosen = -1;                              // into hypotheses; -1: none feasible
  // AlignOptions::shared_frame was asked and the points bore the frame out: it is the pose,
  // and no other start was tried (pose_search.h).
  bool frame_supported = false;
};

struct AlignResult {
  std::vector<NodeMatch> matches;  // one per kept source object (re-ranked when verified)
  float alignment_score = 0.F;     // xi
  // The overlap decision: the verified one (see AlignOptions::min_coverage) when verification
  // is on, else xi > overlap_threshold.
  bool overlapping = false;
  bool overlapping_by_score = false;  // xi > overlap_threshold, whatever the decision used
  double embed_ms = 0.0;
  double match_ms = 0.0;  // similarities, verification and assignment

  // The one-to-one (or, for kTopK, best-per-source) assignment, by source id, and the kept
  // objects it leaves unmatched, ascending.
  std::vector<AssignedMatch> assignment;
  std::vector<std::int32_t> unmatched_source;
  std::vector<std::int32_t> unmatched_reference;

  // Verification. verified = false with verify on: it failed (verification_failure says why)
  // and the ranking and assignment are the plain ones.
  bool verification_attempted = false;
  bool verified = false;
  std::string verification_failure;
  Eigen::Matrix4f coarse_transform = Eigen::Matrix4f::Identity();  // source -> reference
  int consistent_sources = 0;
  // Consistent pairs of the assignment / min(n_src, n_ref) (the overlap decision's value), and
  // their count; both of the first pass when the refinement ran (it keeps that decision).
  float coverage = 0.F;
  int consistent_assigned = 0;
  // The assignment's similarity floor this call used: AlignOptions::min_similarity, or the
  // model's default (kInvariantDefaultMinSimilarity, kDefaultMinSimilarity) when unset.
  float min_similarity = 0.F;
  double verify_ms = 0.0;  // verification + assignment (part of match_ms)
  // The pose search replaced the ranking, assignment and coarse transform (its time, embedding
  // included, is refine_ms, part of match_ms).
  bool refined = false;
  double refine_ms = 0.0;
  // The modalities the embeddings used ("P,S,R,A"; "S,R,A" for graph-only scenes).
  std::string modalities_used;
  AlignTrace trace;
};

enum class RegistrationMethod { kNodeMatches, kFullCloud };

struct RegisterOptions {
  AlignOptions align;
  RegistrationMethod method = RegistrationMethod::kNodeMatches;
  float inlier_threshold = 0.03F;  // metres
  double confidence = 0.999;
  bool refine_icp = true;
  // The final fit from a verified alignment: object-level ICP on the matched objects' points
  // (voxel-downsampled) from the pose search's transform, accepted when at least this share of
  // the matched source points lies within inlier_threshold of the matched reference points.
  float min_fitness = 0.2F;
  // That fit's object ICP (coarse-to-fine distances, Gauss-Newton steps per distance, the finest
  // stage's tilt) and the points per object it runs on: RegisterFromPose's PoseFitConfig, whose
  // min_fitness is the field above. Chosen on validation (`sgalign tune`,
  // docs/tune/sgalign-inv-pose-fit.md). Checked by Register: 1..4 distances in (0, 2] m, coarse
  // to fine; 1..100 steps; tilt 0..0.5 rad; 1..65,536 samples.
  ObjectIcpConfig fit_icp = PoseFitConfig{}.icp;
  std::size_t fit_source_samples = PoseFitConfig{}.source_samples;
  std::size_t fit_reference_samples = PoseFitConfig{}.reference_samples;
  // When that is rejected (or the pair did not verify): the paper's fit on descriptors of the
  // matched objects; when that fails too and the overlap check accepts the pair
  // (AlignResult::overlapping) and this is on, the whole clouds (about a second a pair; off by
  // default).
  bool full_cloud_fallback = false;
};

// How a mosaic combines its scenes (docs/mosaicking.md).
enum class MosaicMethod {
  // The product's default (method.md section 6): every pair screened on cached embeddings
  // (pair_screening.h), the candidates registered, and all edges combined by the robust pose
  // graph (pose_graph.h): a scene that does not overlap the origin is placed through any chain,
  // and a wrong edge is rejected.
  kGlobal,
  // The paper's protocol: every scene registered to the origin only (CombineToOrigin).
  kToOrigin,
};

struct MosaicOptions {
  RegisterOptions registration;
  int origin_index = 0;  // which scene is the common frame
  MosaicMethod method = MosaicMethod::kGlobal;
  PairScreeningConfig screening;  // kGlobal
  PoseGraphConfig pose_graph;     // kGlobal
};

// Step 1 of a global mosaic: the candidate pairs, and what the pose graph needs of each scene.
struct MosaicScreening {
  PairScreening pairs;
  std::vector<Eigen::Vector3f> scene_centres;  // per scene, the mean of its object points
  double embed_ms = 0.0;                       // the screening embeddings (cache misses)
};

// Progress and cancellation for long jobs. Both may be null.
struct JobControl {
  std::function<void(int done, int total)> on_progress;
  const std::atomic<bool>* cancelled = nullptr;
};

struct PipelineCacheStats {
  std::uint64_t hits = 0;
  std::uint64_t misses = 0;
  std::size_t entries = 0;
};

class AlignmentPipeline {
 public:
  virtual ~AlignmentPipeline() = default;

  // Feature-cache counters since creation (all zero for a pipeline without a cache).
  virtual PipelineCacheStats cache_stats() const { return {}; }
  // The model variant a request with an empty AlignOptions::model_variant gets ("sgaligner",
  // "sgalign-inv"; empty for a pipeline without a model), and every variant it serves.
  virtual std::string model_variant() const { return {}; }
  virtual std::vector<std::string> model_variants() const {
    std::string v = model_variant();
    return v.empty() ? std::vector<std::string>{} : std::vector<std::string>{std::move(v)};
  }

  virtual StatusOr<AlignResult> Align(const SceneGraph& source, const SceneGraph& reference,
                                      const AlignOptions& options) const = 0;
  virtual StatusOr<RegistrationResult> Register(const SceneGraph& source,
                                                const SceneGraph& reference,
                                                const RegisterOptions& options) const = 0;
  // Step 1 of a global mosaic (MosaicMethod::kGlobal): every pair of `scenes` scored on one
  // cached embedding per scene (pair_screening.h; the pose-invariant model's where the
  // pipeline has it), the candidates chosen by options.screening. Errors: as Align's for a scene
  // the model cannot embed; an invalid screening config is INVALID_ARGUMENT.
  virtual StatusOr<MosaicScreening> ScreenMosaic(std::span<const SceneGraph* const> scenes,
                                                 const MosaicOptions& options) const = 0;
  // The pairwise step of a mosaic is Register(); this combines the pairwise results into
  // poses: by options.method, the robust pose graph (CombineGlobal) or the paper's protocol
  // (CombineToOrigin). scene_centres: MosaicScreening::scene_centres (may be empty).
  virtual StatusOr<MosaicResult> CombineMosaic(
      int num_scenes, std::vector<MosaicEdge> edges, const MosaicOptions& options,
      std::span<const Eigen::Vector3f> scene_centres) const = 0;
};

struct PipelineConfig {
  std::string model_path;       // safetensors weights (models/...)
  std::string vocabulary_path;  // attribute vocabulary shipped with the model
  // A world-frame model (variant "sgaligner") whose similarities under a pose the pose search
  // of an invariant model's verified pairs uses (AlignOptions::refine); empty: none (a
  // world-frame main model is its own). Same vocabulary.
  std::string refinement_model_path;
  PoseSearchConfig pose_search;              // pose_search.h
  int threads_per_job = 1;                   // threads one Embed() call may use
  std::size_t feature_cache_entries = 1024;  // scenes whose features are kept (LRU)
  // Arithmetic of the models' object encoder (model::ModelOptions::precision): FP32 by default;
  // bf16 needs a CPU with AVX512-BF16, else creating the pipeline fails (FAILED_PRECONDITION).
  model::kernels::Precision precision = model::kernels::Precision::kFp32;
};

// The real pipeline: pre-processing + SGAligner model + node matching + geometry.
StatusOr<std::unique_ptr<AlignmentPipeline>> CreateAlignmentPipeline(const PipelineConfig& config);

}  // namespace sgalign
