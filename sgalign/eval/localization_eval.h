// Localisation of a local sub-scene in its prior map (the paper's Table 7, scenario (i): a local
// 3D scene aligned to the larger scene graph of the entire scan, no changes, full overlap): the
// report section "localization" of `sgalign eval --tasks localization`.
//
//   SGALIGN_ASSIGN_OR_RETURN(LocalizationEvalResult r, EvaluateLocalization(root, *pipeline, {}));
//   report["localization"] = LocalizationJson(r);
//
// Protocol, per sub-scene "<scan>_<k>" of the split (subscenes/<split>_subscenes.txt order; the
// first `max_subscenes` when > 0) and per frame setting: the map is its scan's whole scene graph
// (LoadBenchmarkScans: 3RScan/<scan> with 3DSSG/objects.json), in the scan's frame. "same_frame":
// the sub-scene as stored (in the scan's frame, ground truth the identity); "moved": the
// sub-scene moved by its stored random transform M (benchmark.md), ground truth M^-1. The pair
// goes through Localize (localization.h), the code a localize job runs, with the service's
// default options and every map object ranked (LocalizeOptions::top_k = the map's object count).
// Anchors: the sub-scene's kept objects whose id is an object of the scan (object ids are the
// room's instance ids).
//  - Node matching: per anchor, the rank of its true map object in the answer's ranking (the
//    verified re-ranking the service returns; "similarity": the plain similarity ranking of the
//    paper, AlignTrace::similarity_matches), candidates = the map's objects; MRR and Hits@1..5
//    micro-averaged over anchors; a true object outside the list counts 1/rank = 0. Assignment
//    precision (correct / assigned) and recall (correct / anchors).
//  - Registration: RRE (deg), RTE (cm) of the pose against the ground truth (means and medians
//    over the localised sub-scenes); RMSE over the sub-scene's object points (all of them lie in
//    the map); registration recall RR = RMSE < 0.2 m over all sub-scenes (a failed localisation is
//    not registered). Which seed gave the pose.
//  - Scores: the verified share, the mean scan coverage and the mean xi (normalised by the map).
// Intervals: 95 % by room (bootstrap.h) for MRR, Hits@1 and RR.
//
// Errors: a split or scan that cannot be loaded, a sub-scene whose scan is missing, a pipeline
// error other than a rejected scene (FAILED_PRECONDITION: counted in `rejected`, not localised).
// Thread-safety: EvaluateLocalization runs `threads` threads; the pipeline must be thread-safe.
#pragma once

#include <array>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sgalign/core/status.h"
#include "sgalign/pipeline/localization.h"
#include "sgalign/pipeline/pipeline.h"

namespace sgalign {

struct LocalizationEvalConfig {
  std::string split = "val";
  bool same_frame = true;
  bool moved = true;
  int max_subscenes = 0;    // > 0: the first this many sub-scenes of the split
  LocalizeOptions options;  // top_k is set per pair (every map object ranked)
  int threads = 1;
  std::function<void(int done, int total)> progress;  // never concurrently
};

struct LocalizationRecord {
  std::string subscene_id;
  std::string room;
  bool moved = false;
  bool rejected = false;  // the pipeline rejected a scene (FAILED_PRECONDITION)
  int scan_objects = 0;
  int map_objects = 0;
  std::vector<int> ranks;             // per anchor, verified ranking; 0 = not in the list
  std::vector<int> similarity_ranks;  // per anchor, the paper's similarity ranking
  int assigned = 0;
  int assigned_correct = 0;
  bool verified = false;
  bool localized = false;
  std::string seed;
  double rre_deg = 0.0;
  double rte_cm = 0.0;
  double rmse = 0.0;
  bool registered = false;   // localized && rmse < 0.2 m
  bool map_refined = false;  // the map refinement replaced the registration's pose
  float map_fitness = 0.F;
  // For choosing the refinement's thresholds: the registration's own answer and the
  // refinement's best pose, each with its fitness on the map and RMSE against the truth.
  bool registration_success = false;
  float registration_fitness = 0.F;
  double registration_rmse = 0.0;
  bool refinement_ran = false;
  float refined_fitness = 0.F;
  double refined_rmse = 0.0;
  float scan_coverage = 0.F;
  float xi = 0.F;
  double ms = 0.0;
};

struct LocalizationEvalResult {
  std::vector<LocalizationRecord> records;  // same frame first, then moved, in split order
  LocalizationEvalConfig config;
};

StatusOr<LocalizationEvalResult> EvaluateLocalization(const std::filesystem::path& dataset_root,
                                                      const AlignmentPipeline& pipeline,
                                                      const LocalizationEvalConfig& config);

// localization/{split, subscenes, <setting>: {pairs, anchors, mrr, hits[1..5], mrr_ci95,
// hits1_ci95, similarity: {mrr, hits}, assignment: {precision, recall}, verified, localized, rr,
// rr_ci95, rre_deg_mean/median, rte_cm_mean/median, seeds{}, scan_coverage, xi, ms_mean,
// ms_median, rejected, refinement_grid: [{run_below_fitness, min_gain, min_fitness, rr,
// localized_wrong (placed with RMSE >= 0.2 m), map_refined}]},
// paper: Table 7 (i)}. The grid replays the refinement's decision on the recorded fitnesses for
// run_below_fitness up to the configured one (the refinement ran below it) and min_gain values.
nlohmann::json LocalizationJson(const LocalizationEvalResult& result);
std::string RenderLocalizationMarkdown(const nlohmann::json& report);

// The paper's Table 7, row (i) (local scene on its prior map, no changes; 827 pairs, real
// 3RScan): mean RR (= MRR) and Hits@1..5.
inline constexpr double kPaperLocalizationMrr = 0.970;
inline constexpr std::array<double, 5> kPaperLocalizationHits = {0.952, 0.976, 0.989, 0.993, 0.995};
inline constexpr int kPaperLocalizationPairs = 827;

}  // namespace sgalign
