// Geometry evaluation on a benchmark split (method.md section 5; benchmark.md "Report"): the
// overlap check, registration for K = 1, 2, 3 and mosaicking, each for SGAligner's node matches
// and for the full-cloud baseline, side by side on the same pairs and scans.
//
//   SGALIGN_ASSIGN_OR_RETURN(auto pipeline, CreateAlignmentPipeline(config));
//   SGALIGN_ASSIGN_OR_RETURN(GeometryEvalResult r, EvaluateGeometry(root, *pipeline, {}));
//   report.update(GeometryEvalJson(r));   // "overlap_check", "registration", "mosaicking"
//
// Protocol, per frame setting ("same_frame": every sub-scene in its scan's frame, as the paper;
// "moved": each sub-scene moved by its stored random transform, benchmark.md):
//  - Node matches come from AlignmentPipeline::Align (top-3 reference candidates per source
//    node, the alignment score xi, the embedding and matching times), once per pair.
//  - Overlap check: every overlapping pair of the split plus as many non-overlapping pairs
//    (different scans; a seeded sample when the split lists more). SGAligner: xi > threshold.
//    Baseline: CheckFullCloudOverlap's inlier ratio > threshold (a failed fit is 0).
//  - Registration: every overlapping pair with overlap >= 10 %. "kK": RegisterFromObjectMatches
//    on the top-K candidates of every source node; "anchors": on the ground-truth node matches
//    (the node-match method's upper bound); "full_cloud": FPFH + RANSAC on the two whole
//    sub-scene clouds, the same parameters (registration.h). Ground truth: identity in the same
//    frame, M_ref M_src^-1 when moved. RMSE over the source points in the overlap (within
//    kOverlapPointRadius of a reference point in the true frame: OverlapSourcePoints). Modified
//    Chamfer distance with the whole scan, in each sub-scene's frame, as the raw clouds P_raw,
//    Q_raw. A pair whose scene the pipeline rejects (FAILED_PRECONDITION from pre-processing) is a
//    failed registration for the node-match methods, and xi = 0; it is counted.
//  - Mosaicking: per scan, every other sub-scene registered to the first (lowest index)
//    sub-scene, CombineToOrigin, MergeMosaic, the merged cloud moved into the scan frame and
//    compared with the whole scan (reconstruction_metrics.h, 0.05 m). Methods: "sgaligner"
//    (node matches, K = mosaic_top_k), "full_cloud", and "ground_truth" (true poses: what the
//    sub-scenes can cover at best). A registration already run for an overlapping pair of the
//    two sub-scenes (either direction) is reused.
//
// Cost and times: each sub-scene's descriptors (FPFH of its whole cloud and of each object) are
// computed once per setting, scan by scan, and reused by every method and pair that needs them
// (RegisterFromObjectFeatures, CheckFullCloudOverlapWithFeatures); the measured time of the
// descriptors a registration uses is added to that registration's time, so each recorded time
// is what a cold call would spend: descriptors + matching + fit + ICP, plus embedding and node
// matching for SGAligner. Pre-processing is part of embedding unless the pipeline's feature
// cache already holds the scene (give the pipeline feature_cache_entries = 0 for cold times).
// Times are wall-clock milliseconds; with threads > 1 they include contention for the cores.
//
// Errors: a split that cannot be loaded, a pipeline error other than a rejected scene, an
// invalid configuration (INVALID_ARGUMENT). Thread-safety: EvaluateGeometry uses `threads`
// threads internally; the pipeline must be thread-safe (AlignmentPipeline is).
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sgalign/core/status.h"
#include "sgalign/geometry/metrics/reconstruction_metrics.h"
#include "sgalign/geometry/metrics/registration_metrics.h"
#include "sgalign/geometry/registration.h"
#include "sgalign/pipeline/pipeline.h"

namespace sgalign {

// ---- The overlap check's decision metrics (one definition each) ----

// Precision = TP / (TP + FP), recall = TP / (TP + FN), F1 = 2 P R / (P + R); each 0 when its
// denominator is 0 (a method that never answers "overlapping" has precision 0).
struct DecisionMetrics {
  int true_positives = 0;
  int false_positives = 0;
  int false_negatives = 0;
  int true_negatives = 0;
  double precision = 0.0;
  double recall = 0.0;
  double f1 = 0.0;
};

// A pair is predicted overlapping when values[i] > threshold; labels[i] is the truth. The two
// spans have equal sizes (checked: INVALID_ARGUMENT otherwise).
StatusOr<DecisionMetrics> ScoreOverlapDecisions(std::span<const float> values,
                                                std::span<const std::uint8_t> labels,
                                                float threshold);

// The precision/recall curve: one point per distinct value v, from the largest down, where the
// pairs with value >= v are predicted overlapping (any threshold in [next lower value, v) gives
// this point under the strict "> threshold" rule).
struct CurvePoint {
  float min_value = 0.F;
  double precision = 0.0;
  double recall = 0.0;
  double f1 = 0.0;
};
StatusOr<std::vector<CurvePoint>> PrecisionRecallCurve(std::span<const float> values,
                                                       std::span<const std::uint8_t> labels);
// Area under the curve as a step function: sum over points of (R_i - R_{i-1}) P_i, R_0 = 0.
double AveragePrecision(std::span<const CurvePoint> curve);

// ---- Overlap ranges of the registration table: [10, 30), [30, 60), [60, 100] percent ----
inline constexpr std::array<const char*, 3> kRegistrationOverlapRanges = {"10-30", "30-60", "60+"};
int RegistrationOverlapRange(double overlap);  // -1 below 10 %

// ---- Configuration and per-pair records ----

struct GeometryEvalConfig {
  std::string split = "test";
  bool same_frame = true;
  bool moved = true;
  bool overlap_check = true;
  bool registration = true;
  bool mosaicking = true;

  std::vector<int> top_k = {1, 2, 3};  // registration from node matches, each 1..3
  bool anchors = true;                 // also register from the ground-truth node matches
  int mosaic_top_k = 2;                // K of the node matches of a mosaic's registrations
  std::string modalities = "P,S,R,A";  // of the model's joint embedding
  std::vector<float> xi_thresholds = {0.2F, 0.4F};  // paper text / reference code
  float baseline_threshold = 0.05F;                 // on the full-cloud fit's inlier ratio
  // The full-cloud FPFH + RANSAC baseline of every pair. Off (overlap check only, e.g. for
  // tuning the overlap decisions): no descriptors are computed and the report has no baseline.
  bool full_cloud_baseline = true;
  RegistrationConfig registration_config;  // shared by every method
  // Verified node matching (AlignOptions::verify and the fields after it): the "verified"
  // overlap decision and the "verified" registration (the pipeline's Register with
  // verification: consistent one-to-one pairs, the coarse transform as prior and seed). The
  // kK rows keep the paper's plain ranking (verify off).
  bool verified = true;
  AlignOptions verified_align;
  bool full_cloud_fallback = false;  // RegisterOptions::full_cloud_fallback
  // RegisterOptions::min_fitness of the verified registration. 0 keeps every fit's transform,
  // so that a threshold can be applied afterwards to RegistrationRecord::fitness (the tuning
  // command does).
  float min_fitness = RegisterOptions{}.min_fitness;
  // RegisterOptions' final-fit settings of the verified registration (the tuning command varies
  // them).
  ObjectIcpConfig fit_icp = RegisterOptions{}.fit_icp;
  std::size_t fit_source_samples = RegisterOptions{}.fit_source_samples;
  std::size_t fit_reference_samples = RegisterOptions{}.fit_reference_samples;

  int max_pairs = 0;  // > 0: a seeded sample of this many overlapping pairs (0 = all)
  int max_scans = 0;  // > 0: mosaics of the first this many scans (0 = all)
  std::uint64_t seed = 1;
  int threads = 1;
  // Called after each finished unit of work, from worker threads, never concurrently.
  std::function<void(const std::string& stage, int done, int total)> progress;
};

Status ValidateGeometryEvalConfig(const GeometryEvalConfig& config);

struct OverlapRecord {
  std::string src_id, ref_id;
  std::string room;  // of the source (RoomOf), the unit a paired bootstrap resamples
  bool moved = false;
  bool overlapping = false;  // the truth
  bool rejected = false;     // the pipeline rejected a scene (xi = 0)
  float xi = 0.F;
  double embed_ms = 0.0;
  double match_ms = 0.0;
  float baseline_value = 0.F;  // inlier ratio of the full-cloud fit (0 when it failed)
  double baseline_ms = 0.0;
  // The verified decision (config.verified): AlignResult::overlapping with verification on.
  bool verified = false;
  int consistent_sources = 0;   // the fit's support
  int consistent_assigned = 0;  // consistent pairs of the assignment
  float coverage = 0.F;
  bool verified_overlapping = false;
  double verified_ms = 0.0;  // embedding + matching with verification and assignment
};

struct RegistrationRecord {
  std::string src_id, ref_id;
  std::string room;  // of the pair (RoomOf), the unit of RR's confidence interval
  double overlap = 0.0;
  bool moved = false;
  std::string method;  // "k1", "k2", "k3", "anchors", "verified", "full_cloud"
  bool success = false;
  std::string seed;  // "verified": where the transform came from (RegistrationSeedName)
  std::string failure_reason;
  PairRegistrationMetrics metrics;
  int correspondences = 0;
  int inliers = 0;
  // RegistrationResult::fitness: the share of the fit's source points within the inlier
  // threshold of the reference's (of the matched objects for "verified"); kept for a failed fit.
  float fitness = 0.F;
  double align_ms = 0.0;         // embedding + matching (0 for "anchors" and "full_cloud")
  double registration_ms = 0.0;  // the geometric registration itself
};

struct MosaicRecord {
  std::string scan_id;
  bool moved = false;
  std::string method;  // "sgaligner", "full_cloud", "ground_truth"
  int subscenes = 0;
  int placed = 0;  // sub-scenes the mosaic placed (the origin included)
  ReconstructionMetrics metrics;
  double ms = 0.0;  // registrations of the mosaic's edges (reused ones included)
};

struct GeometryEvalResult {
  std::vector<OverlapRecord> overlap;
  std::vector<RegistrationRecord> registration;
  std::vector<MosaicRecord> mosaic;
  int skipped_pairs = 0;  // overlap < 10 % or no shared point: not registered
  GeometryEvalConfig config;
};

StatusOr<GeometryEvalResult> EvaluateGeometry(const std::filesystem::path& dataset_root,
                                              const AlignmentPipeline& pipeline,
                                              const GeometryEvalConfig& config);

// The report sections, fractions in [0, 1] (RR, FMR, precision, recall, F1), RRE in degrees, RTE
// in centimetres, CD in square metres, Acc/Comp in metres, times in ms:
//   overlap_check/<setting>/{pairs, sgaligner, full_cloud, verified, speedup}; "verified": the
//     decision's P/R/F1 and ms, and the curve over value = coverage when verified with at least
//     min_consistent consistent sources, else 0
//   registration/<setting>/<k1|k2|k3|anchors|verified|full_cloud>/{pairs, rr, fmr, rre, rte, cd,
//   ...,
//                                                        per_overlap/<range>/{...}}
//   mosaicking/<setting>/<sgaligner|full_cloud|ground_truth>/{acc, comp, precision, ...}
// Sections of tasks that did not run are absent.
nlohmann::json GeometryEvalJson(const GeometryEvalResult& result);

// Markdown tables of those sections (made from the JSON only). `report` is the whole report;
// its "meta" (command, preset, seed), when present, is named under every table.
std::string RenderGeometryMarkdown(const nlohmann::json& report);

}  // namespace sgalign
