// Localisation in a prior map (paper Sec. 4.4, Table 7; method.md section 6): a
// local scan is aligned to a larger map (a full scan, or the fused scenes of a mosaic:
// mosaic_map.h) by the pipeline's own node matching and registration, and gets its pose in the
// map's frame.
//
//   SGALIGN_ASSIGN_OR_RETURN(LocalizationResult r, Localize(pipeline, scan, map, options));
//   if (r.localized) use(r.pose);   // p_map = pose * p_scan
//
// What runs: AlignmentPipeline::Align(scan, map) for the node matches the answer reports (top-K
// candidates among the map's objects, the verified one-to-one assignment), then
// AlignmentPipeline::Register(scan, map) for the pose, both with options.registration (the first
// with top_k = options.top_k), exactly as an align and a register job would. The map is much larger
// than the scan: most map objects have no counterpart in it. The pipeline's alignment score xi is
// normalised by the reference's object count (the paper's definition), so it is small for a large
// map whatever the scan; the scan's coverage below is what says how much of the scan the map
// explains (consistent assigned pairs / the scan's kept objects), and the verified overlap decision
// already divides by the smaller scene. Unmatched map objects only appear in unmatched_reference.
//
// Errors: top_k < 0 or a refinement config out of range (INVALID_ARGUMENT: schedule values and
// inlier_distance finite and > 0, min_gain and min_fitness in [0, 1]); those of Align and Register
// (INVALID_ARGUMENT for bad options, FAILED_PRECONDITION for a scene that pre-processing rejects).
// Thread-safety: as the pipeline's (any thread).
#pragma once

#include <vector>

#include "sgalign/core/scene_graph.h"
#include "sgalign/core/status.h"
#include "sgalign/pipeline/pipeline.h"

namespace sgalign {

// The pose refined on the whole map (the localisation-specific step): the registration fits only
// the matched objects, and where the scan sees parts of long objects (walls and floors of a
// corridor, seen in part against their whole extent in the map) their centres and a tight ICP
// leave the pose slid along them. Here every point of the scan's objects is fitted to every point
// of the map's objects by point-to-plane ICP with a shrinking correspondence distance
// (`schedule`, metres, each stage on clouds voxel-downsampled to a tenth of its distance, at
// least 2 cm), from the registration's transform and from the verified coarse transform. The
// result is judged by its fitness on the map: the share of the scan's points within
// `inlier_distance` of a map point. The best start's result replaces the pose when its fitness
// reaches `min_fitness` and, where the registration succeeded, exceeds the registration's by
// `min_gain`. The scan lies inside the map, so a correct pose has nearly all of its points on
// the map, a slid one fewer (on the validation split: correct poses 0.90-0.99, median 0.98; the
// refinement's wrong poses, from a wrong coarse transform, 0.46-0.83); a registration whose fitness
// is already at least `run_below_fitness` is kept without refining. Defaults chosen on the
// validation split (docs/localization.md).
struct MapRefinementConfig {
  bool enabled = true;
  std::vector<float> schedule = {0.8F, 0.4F, 0.2F, 0.1F, 0.05F};
  float inlier_distance = 0.05F;
  float min_gain = 0.02F;
  float min_fitness = 0.9F;
  // The refinement runs only when the registration failed or its fitness on the map is below
  // this (a correct pose has nearly every scan point on the map); 1 or more: always.
  float run_below_fitness = 0.9F;
};

struct LocalizeOptions {
  // Node matching and registration of the scan against the map (the registration takes
  // registration.align.top_k candidates per scan object where it uses top-K matches).
  RegisterOptions registration;
  // Candidates reported per scan object in the answer's node matches; 0 = registration.align.top_k.
  // A report that ranks every map object asks for the map's object count.
  int top_k = 0;
  MapRefinementConfig refinement;
};

struct LocalizationResult {
  bool localized = false;  // the registration succeeded, or the map refinement placed the scan
  Eigen::Matrix4f pose = Eigen::Matrix4f::Identity();  // scan -> map; identity when not localized
  AlignResult alignment;                               // node matching against the map
  RegistrationResult registration;                     // the pose's evidence
  int scan_objects = 0;       // kept by pre-processing (one node match each)
  int map_objects = 0;        // objects of the map as given
  float scan_coverage = 0.F;  // consistent assigned pairs / scan_objects (0 when none kept)
  // The map refinement: whether it replaced the registration's pose, the fitness on the map of
  // the registration's transform (0 when it failed) and of the answer's pose.
  bool map_refined = false;
  float registration_map_fitness = 0.F;
  float map_fitness = 0.F;
  // The refinement's best pose and its fitness, whether it was taken or not (identity and 0
  // when the refinement did not run), for choosing min_gain on validation.
  bool refinement_ran = false;
  Eigen::Matrix4f refined_pose = Eigen::Matrix4f::Identity();
  float refined_fitness = 0.F;
  double refine_ms = 0.0;
  double elapsed_ms = 0.0;
};

StatusOr<LocalizationResult> Localize(const AlignmentPipeline& pipeline, const SceneGraph& scan,
                                      const SceneGraph& map, const LocalizeOptions& options);

}  // namespace sgalign
