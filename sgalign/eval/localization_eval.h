// Alignment of a local 3D scene to a prior map (the paper's Sec. 4.4, Table 7): the report section
// "localization" of `sgalign eval --tasks localization`.
//
//   SGALIGN_ASSIGN_OR_RETURN(LocalizationEvalResult r, EvaluateLocalization(root, *pipeline, {}));
//   report["localization"] = LocalizationJson(r);
//
// Scenarios (each pair goes through Localize, localization.h, the code a localize job runs, with
// the service's default options and every map object ranked: LocalizeOptions::top_k = the map's
// object count):
//  (i)   "unchanged": each sub-scene "<scan>_<k>" of the split (subscenes/<split>_subscenes.txt
//        order; the first `max_subscenes` when > 0) against its scan's whole scene graph
//        (LoadBenchmarkScans: 3RScan/<scan> with 3DSSG/objects.json): no changes, full overlap.
//  (ii)  "changed_scan": each rescan of the split (3RScan/3RScan.json; the first `max_rescans`
//        when > 0), whole, against its reference scan, whole: a map with changes (objects moved,
//        removed, added, relabelled).
//  (iii) "changed_local": each sub-scene of those rescans against each sub-scene of their
//        reference scan that it overlaps: a local scene on a local map with changes. Overlap as
//        the benchmark's pairs define it (benchmark.md), measured across two captures: the share
//        of the source's object points within kChangedLocalOverlapDistance of a reference point
//        under the true transform, in [0.1, 0.9], and at least one anchor.
// Frame settings: "same_frame": the source in the map's frame (ground truth the identity);
// "moved": for (i) the sub-scene moved by its stored random transform M (ground truth M^-1), for
// (ii) and (iii) the rescan in its own frame as stored (ground truth its transform to the
// reference). Anchors: for (i) and (ii) the source's kept objects whose id is an object of the map
// (object ids are the room's instance ids; a moved or relabelled object keeps its id, an added one
// has none in the map); for (iii) the ids with at least kMinAnchorPoints points in both, as the
// benchmark's pairs count them.
//  - Node matching: per anchor, the rank of its true map object in the answer's ranking (the
//    verified re-ranking the service returns; "similarity": the plain similarity ranking of the
//    paper, AlignTrace::similarity_matches), candidates = the map's objects; MRR and Hits@1..5
//    micro-averaged over anchors; a true object outside the list counts 1/rank = 0. Assignment
//    precision (correct / assigned) and recall (correct / anchors).
//  - Registration: RRE (deg), RTE (cm) of the pose against the ground truth (means and medians
//    over the localised pairs); RMSE over the source's object points (the pose's error, whatever
//    moved); registration recall RR = RMSE < 0.2 m over all pairs (a failed localisation is not
//    registered). Which seed gave the pose.
//  - Scores: the verified share, the mean scan coverage and the mean xi (normalised by the map).
// Intervals: 95 % by room (bootstrap.h) for MRR, Hits@1 and RR.
//
// Errors: a split or scan that cannot be loaded, a sub-scene whose scan is missing, a rescan or
// reference missing from the split's scans, no scenario or setting chosen, a pipeline error other
// than a rejected scene (FAILED_PRECONDITION: counted in `rejected`, not localised). A split
// without rescans leaves (ii) and (iii) empty.
// Thread-safety: EvaluateLocalization runs `threads` threads; the pipeline must be thread-safe.
#pragma once

#include <array>
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "sgalign/core/status.h"
#include "sgalign/pipeline/localization.h"
#include "sgalign/pipeline/pipeline.h"

namespace sgalign {

// Table 7's rows: (i), (ii), (iii) above.
enum class LocalizationScenario { kUnchanged, kChangedScan, kChangedLocal };
inline constexpr std::array<LocalizationScenario, 3> kLocalizationScenarios = {
    LocalizationScenario::kUnchanged, LocalizationScenario::kChangedScan,
    LocalizationScenario::kChangedLocal};
// "unchanged", "changed_scan", "changed_local" (the report's keys), and back.
std::string_view LocalizationScenarioName(LocalizationScenario scenario);
StatusOr<LocalizationScenario> ParseLocalizationScenario(std::string_view name);

// (iii)'s overlap: a source point is seen in the reference when a reference point lies this close
// (metres) under the true transform (two captures never share a point).
inline constexpr float kChangedLocalOverlapDistance = 0.05F;
// Points an object needs in both sub-scenes to be an anchor of (iii) (the benchmark's rule).
inline constexpr int kMinAnchorPoints = 50;

struct LocalizationEvalConfig {
  std::string split = "val";
  bool same_frame = true;
  bool moved = true;
  std::vector<LocalizationScenario> scenarios = {kLocalizationScenarios.begin(),
                                                 kLocalizationScenarios.end()};
  int max_subscenes = 0;    // > 0: (i) on the first this many sub-scenes of the split
  int max_rescans = 0;      // > 0: (ii) and (iii) on the first this many rescans of the split
  LocalizeOptions options;  // top_k is set per pair (every map object ranked)
  int threads = 1;
  std::function<void(int done, int total)> progress;  // never concurrently
};

struct LocalizationRecord {
  LocalizationScenario scenario = LocalizationScenario::kUnchanged;
  std::string subscene_id;  // the source: a sub-scene, or for (ii) a whole rescan
  std::string map_id;       // the map: a whole scan, or for (iii) a sub-scene of the reference
  std::string room;
  bool moved = false;
  double overlap = 0.0;   // (iii): the pair's overlap (above); 1 for (i), 0 for (ii)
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
  // By scenario (config order), then same frame before moved, then in split order.
  std::vector<LocalizationRecord> records;
  LocalizationEvalConfig config;
};

StatusOr<LocalizationEvalResult> EvaluateLocalization(const std::filesystem::path& dataset_root,
                                                      const AlignmentPipeline& pipeline,
                                                      const LocalizationEvalConfig& config);

// localization/{split, subscenes, scenarios[], <setting>: {pairs, anchors, mrr, hits[1..5],
// mrr_ci95, hits1_ci95, similarity: {mrr, hits}, assignment: {precision, recall}, verified,
// localized, rr, rr_ci95, rre_deg_mean/median, rte_cm_mean/median, seeds{}, scan_coverage, xi,
// ms_mean, ms_median, rejected, refinement_grid: [{run_below_fitness, min_gain, min_fitness, rr,
// localized_wrong (placed with RMSE >= 0.2 m), map_refined}]},
// paper: Table 7 (i), changed_scan / changed_local: {<setting>: {the same without the grid},
// paper: Table 7 (ii) / (iii)}, per_subscene[] (every pair, with its scenario and map)}. Setting
// keys at the top level are scenario (i)'s, as before (ii) and (iii) existed. The grid replays the
// refinement's decision on the recorded fitnesses for run_below_fitness up to the configured one
// (the refinement ran below it) and min_gain values.
nlohmann::json LocalizationJson(const LocalizationEvalResult& result);
std::string RenderLocalizationMarkdown(const nlohmann::json& report);

// The paper's Table 7, row (i) (local scene on its prior map, no changes; 827 pairs, real
// 3RScan): mean RR (= MRR) and Hits@1..5.
inline constexpr double kPaperLocalizationMrr = 0.970;
inline constexpr std::array<double, 5> kPaperLocalizationHits = {0.952, 0.976, 0.989, 0.993, 0.995};
inline constexpr int kPaperLocalizationPairs = 827;
// Rows (ii) (a scene on a prior map with changes; 110 pairs) and (iii) (a local scene on a local
// prior map with changes; 2262 pairs).
inline constexpr double kPaperChangedScanMrr = 0.934;
inline constexpr std::array<double, 5> kPaperChangedScanHits = {0.907, 0.933, 0.960, 0.966, 0.972};
inline constexpr int kPaperChangedScanPairs = 110;
inline constexpr double kPaperChangedLocalMrr = 0.886;
inline constexpr std::array<double, 5> kPaperChangedLocalHits = {0.833, 0.894, 0.928, 0.946, 0.957};
inline constexpr int kPaperChangedLocalPairs = 2262;

}  // namespace sgalign
