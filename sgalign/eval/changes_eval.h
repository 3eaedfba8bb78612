// Change detection on a benchmark split (method.md section 6; docs/change-detection.md): the
// report section "changes" of `sgalign eval --tasks changes`.
//
//   SGALIGN_ASSIGN_OR_RETURN(auto pipeline, CreateAlignmentPipeline(config));
//   SGALIGN_ASSIGN_OR_RETURN(ChangesEvalResult r, EvaluateChanges(root, *pipeline, {}));
//   report["changes"] = ChangesJson(r);
//
// Protocol: every rescan of the split's rooms (3RScan/3RScan.json) against its reference scan,
// whole scans as the loaders give them, each in its own frame, through the same code a changes
// job runs (AlignRescan, then ClassifyAlignedRescan: change_detection.h). Ground truth, by object
// id (ids are shared by the scans of a room): a reference object listed as removed is removed, one
// in "rigid" is moved (with its motion), one in "relabelled" is relabelled, any other one present
// in the rescan is unchanged; a rescan object listed as added is added. Objects the truth cannot
// place (a reference object missing from the rescan without being listed as removed, a rescan
// object missing from the reference without being listed as added) are left out, and counted.
//
// Per class: a prediction of a pair (unchanged, moved, relabelled) is right when both ids are the
// same object and its true class is that class; removed / added when the object's true class is
// that. Precision, recall and F1 are pooled over the split, with 95 % intervals by room
// (bootstrap.h). Moved objects predicted right: the motion's rotation error (degrees, geodesic)
// and the distance between where the predicted and the true motion put the reference object's
// centre (cm). Per rescan: the registration's RRE / RTE against the true transform.
//
// A grid (config.grid) re-classifies the same registrations under other thresholds, for choosing
// the defaults on validation.
//
// Errors: a split that cannot be loaded, a pipeline error. Thread-safety: EvaluateChanges runs
// the rescans on `threads` threads; the pipeline must be thread-safe (AlignmentPipeline is).
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sgalign/core/status.h"
#include "sgalign/eval/bootstrap.h"
#include "sgalign/pipeline/change_detection.h"
#include "sgalign/pipeline/pipeline.h"

namespace sgalign {

struct ChangesEvalConfig {
  std::string split = "val";
  int max_rescans = 0;  // > 0: the first this many rescans of the split
  ChangeDetectionOptions options;
  // Further classification configs evaluated on the same registrations (may be empty).
  std::vector<ChangeDetectionConfig> grid;
  int threads = 1;
  std::function<void(int done, int total)> progress;  // after each rescan, never concurrently
};

// One class's counts (pooled) with intervals by room.
struct ChangeClassScore {
  int truth = 0;
  int predicted = 0;
  int correct = 0;
  double precision = 0.0, recall = 0.0, f1 = 0.0;
  Interval precision_ci{}, recall_ci{}, f1_ci{};
};

struct ChangesRunScores {
  ChangeDetectionConfig config;
  std::vector<ChangeClassScore> classes;  // in kChangeClasses order
  // Moved objects predicted right: errors of their motion.
  std::vector<double> moved_rotation_error_deg;
  std::vector<double> moved_translation_error_cm;
  nlohmann::json wrong;  // every wrong prediction: room, classes, ids, labels, evidence
};

struct RescanRecord {
  std::string rescan_id;
  std::string reference_id;
  bool registered = false;
  double rre_deg = 0.0;
  double rte_cm = 0.0;
  double refined_rre_deg = 0.0;  // the classification's transform (ChangeDetectionResult)
  double refined_rte_cm = 0.0;
  double register_ms = 0.0;
  double classify_ms = 0.0;
  int objects_left_out = 0;  // not placed by the truth
};

struct ChangesEvalResult {
  std::vector<RescanRecord> rescans;
  ChangesRunScores scores;             // config.options.config
  std::vector<ChangesRunScores> grid;  // config.grid, in order
  ChangesEvalConfig config;
};

// The validation grid of `sgalign eval --tasks changes --changes-grid`: one threshold at a time
// varied around `base` (in_place_min_agreement, moved_min_gain, min_motion_translation,
// min_motion_rotation_deg, moved_min_agreement, moved_min_similarity, agreement_tau).
std::vector<ChangeDetectionConfig> ChangesThresholdGrid(const ChangeDetectionConfig& base);

StatusOr<ChangesEvalResult> EvaluateChanges(const std::filesystem::path& dataset_root,
                                            const AlignmentPipeline& pipeline,
                                            const ChangesEvalConfig& config);

// changes/{split, config, rescans, registration{...}, classes{name: {...}}, moved_pose{...},
// grid[...], per_rescan[...]}: fractions in [0, 1], angles in degrees, distances in cm, ms.
nlohmann::json ChangesJson(const ChangesEvalResult& result);
std::string RenderChangesMarkdown(const nlohmann::json& report);

}  // namespace sgalign
