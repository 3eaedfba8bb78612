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
// Each scan's global mosaic is also combined with every kConsistentPairsGrid value of
// PoseGraphConfig::min_consistent_pairs on the same registrations (evidence_grid). With
// batch_subscenes, the first that many sub-scenes of the evaluated scans (many rooms, rescans
// in their own frames) go through the same steps as ONE job: how many kept edges join
// different rooms, how many components mix rooms, and how well each scan's sub-scenes sit
// relative to each other, per grid value.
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

#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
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
  // > 0: also the first this many sub-scenes of the evaluated scans (in scan order) as ONE
  // global mosaic, as a large job of many rooms and their rescans sees them (MosaicBatchRecord).
  int batch_subscenes = 0;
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
  int corrupted_on_cycle = 0;  // of those, on a cycle of the successful edges
  // Of the corrupted edges, those whose ends two edge-disjoint paths of edges not corrupted
  // join: two chains that agree with each other and not with the edge, the least that tells a
  // wrong edge from the right ones (on a single loop, any of its edges may be the wrong one).
  int corrupted_identifiable = 0;
  int identifiable_rejected = 0;  // of those, rejected
  int true_rejected = 0;          // global_corrupted: edges not corrupted but rejected
  double combine_ms = 0.0;
};

// The values of PoseGraphConfig::min_consistent_pairs the report also combines the same
// registrations with (per scan and in the batch), for choosing it on validation.
inline constexpr std::array<int, 8> kConsistentPairsGrid = {0, 3, 4, 5, 6, 7, 8, 9};

// One scan's global mosaic with another min_consistent_pairs.
struct EvidenceCell {
  int min_consistent_pairs = 0;
  int placed = 0;
  int within_target = 0;
  int kept = 0;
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
  std::vector<EvidenceCell> evidence_grid;  // global, per kConsistentPairsGrid value
};

// The batch of many rooms combined with one min_consistent_pairs. A room is a reference scan
// with its rescans (each rescan in its own frame, with its changes).
struct BatchCell {
  int min_consistent_pairs = 0;
  int components = 0;              // over the kept edges; a scene alone is one
  int mixed_components = 0;        // holding sub-scenes of more than one room
  int max_rooms_in_component = 0;  // 1 = no two rooms share a frame
  int cross_room_kept = 0;         // kept edges between sub-scenes of different rooms
  int same_room_kept = 0;
  int room_parts = 0;    // summed over the rooms: the components a room's sub-scenes are in
  int scan_members = 0;  // sub-scenes other than the first of their scan in the batch
  int scan_within = 0;   // of those, in that first's component within 5 cm / 2 deg of it
  double combine_ms = 0.0;
};

struct MosaicBatchRecord {
  int subscenes = 0;
  int scans = 0;
  int rooms = 0;
  std::int64_t screened_pairs = 0;
  int candidates = 0;
  int cross_room_candidates = 0;  // candidates whose sub-scenes are of different rooms
  int registered_ok = 0;
  int cross_room_registered = 0;  // of those, between different rooms
  double register_ms = 0.0;       // all candidate registrations (summed)
  std::vector<BatchCell> grid;    // per kConsistentPairsGrid value
  BatchCell configured;           // with the configured min_consistent_pairs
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
  int skipped_scans = 0;                   // the pipeline rejected a scene (FAILED_PRECONDITION)
  std::optional<MosaicBatchRecord> batch;  // config.batch_subscenes > 0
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
