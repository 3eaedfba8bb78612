// Global mosaicking on a benchmark split (method.md section 6; docs/mosaicking.md): the report
// section "mosaicking" of `sgalign eval --tasks mosaicking`.
//
//   SGALIGN_ASSIGN_OR_RETURN(auto pipeline, CreateAlignmentPipeline(config));
//   SGALIGN_ASSIGN_OR_RETURN(MosaickingEvalResult r, EvaluateMosaicking(root, *pipeline, {}));
//   report["mosaicking"] = MosaickingJson(r);
//
// Protocol, per scan of the split: its sub-scenes are one batch (in the "moved" setting each is
// moved by its stored random transform, so no two share a frame; origin = the lowest sub-scene
// index). The batch goes through the pipeline exactly as a mosaic job goes through a worker:
// AlignmentPipeline::ScreenMosaic, Register of every candidate pair (the later scene to the
// earlier), CombineMosaic. Methods, on the same registrations:
//  - "global": the pose graph on the candidates' edges (MosaicMethod::kGlobal);
//  - "global_corrupted": the same edges with `corrupt_fraction` of the successful ones (at least
//    one per scan that has any) replaced by wrong transforms (a seeded yaw of 30..180 degrees and
//    a shift of 1..3 m applied after the registered transform): how many the cycle checks reject;
//  - "to_origin": the paper's protocol (every sub-scene registered to the origin; registrations of
//    candidate pairs with the origin are reused).
// Per sub-scene: placed or not, RRE (deg) and RTE (cm) of its pose against the ground truth
// M_origin M_i^-1, within target (RTE <= 5 cm and RRE <= 2 deg). Per scan: the merged placed
// clouds moved into the scan frame against the whole scan (reconstruction_metrics.h, 0.05 m),
// the screening's recall of the split's overlapping pairs, edges kept / rejected, and for the
// corrupted run the corrupted edges rejected and the true edges rejected.
//
// Errors: a split that cannot be loaded, a pipeline error other than a rejected scene
// (FAILED_PRECONDITION: the scan is skipped and counted), an invalid configuration.
// Thread-safety: EvaluateMosaicking runs the registrations on `threads` threads; the pipeline
// must be thread-safe (AlignmentPipeline is).
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sgalign/core/status.h"
#include "sgalign/geometry/metrics/reconstruction_metrics.h"
#include "sgalign/pipeline/pipeline.h"

namespace sgalign {

inline constexpr double kMosaicTargetRteCm = 5.0;
inline constexpr double kMosaicTargetRreDeg = 2.0;

struct MosaickingEvalConfig {
  std::string split = "val";
  bool moved = true;  // false: every sub-scene in its scan's frame (the paper's setting)
  int max_scans = 0;  // > 0: the first this many scans of the split
  double corrupt_fraction = 0.1;
  std::uint64_t seed = 1;
  MosaicOptions options;  // method is set per run; screening, pose graph, registration as given
  int threads = 1;
  std::function<void(int done, int total)> progress;  // after each scan, never concurrently
};

struct MosaicSceneRecord {
  std::string subscene_id;
  bool placed = false;
  double rre_deg = 0.0;  // when placed
  double rte_cm = 0.0;
  bool within_target = false;
};

struct MosaicRunRecord {
  std::string method;  // "global", "global_corrupted", "to_origin"
  std::vector<MosaicSceneRecord> scenes;
  ReconstructionMetrics map;
  int edges_kept = 0;
  int edges_rejected = 0;
  int corrupted = 0;           // global_corrupted: edges made wrong
  int corrupted_rejected = 0;  // of those, rejected
  int corrupted_on_cycle = 0;  // of those, on a cycle of the successful edges (detectable)
  int true_rejected = 0;       // global_corrupted: edges not corrupted but rejected
  double combine_ms = 0.0;
};

struct MosaicScanRecord {
  std::string scan_id;
  std::string room;
  int subscenes = 0;
  std::int64_t screened_pairs = 0;
  int candidates = 0;
  int overlapping_pairs = 0;       // the split's overlapping pairs within the scan
  int overlapping_candidates = 0;  // of those, among the candidates
  int registered_ok = 0;           // candidate registrations that succeeded
  double screen_ms = 0.0;          // embedding + scoring
  double score_ms = 0.0;           // the scoring alone
  double register_ms = 0.0;        // all candidate registrations (summed)
  std::vector<MosaicRunRecord> runs;
};

// The screening of all the evaluated sub-scenes as ONE batch (scans of many rooms, as a large
// mosaic job sees them): how many pairs it keeps, and which.
struct SplitScreeningRecord {
  int subscenes = 0;
  std::int64_t screened_pairs = 0;
  int candidates = 0;
  int same_scan_candidates = 0;  // both sub-scenes of one scan
  int overlapping_pairs = 0;     // the split's overlapping pairs among them
  int overlapping_candidates = 0;
  double embed_ms = 0.0;  // the pipeline's screening embeddings (cached by the per-scan runs)
  double score_ms = 0.0;
  int top_k = 0;
  float min_score = 0.F;
};

struct MosaickingEvalResult {
  std::vector<MosaicScanRecord> scans;
  SplitScreeningRecord split_screening;  // with the configured screening
  // The same for a grid of screening settings (top_k 1..6 x min_score 0.5..0.9 and none), for
  // choosing the defaults on validation.
  std::vector<SplitScreeningRecord> screening_grid;
  int skipped_scans = 0;  // the pipeline rejected a scene (FAILED_PRECONDITION)
  MosaickingEvalConfig config;
};

StatusOr<MosaickingEvalResult> EvaluateMosaicking(const std::filesystem::path& dataset_root,
                                                  const AlignmentPipeline& pipeline,
                                                  const MosaickingEvalConfig& config);

// mosaicking/{setting, config, scans, screening{...}, <method>{...}, per_scan[...]}: fractions
// in [0, 1], RRE in degrees, RTE in centimetres, Acc/Comp in metres, times in ms.
nlohmann::json MosaickingJson(const MosaickingEvalResult& result);
std::string RenderMosaickingMarkdown(const nlohmann::json& report);

}  // namespace sgalign
