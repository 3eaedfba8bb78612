// Localisation in a prior map (paper Sec. 4.4, Table 7 scenario (i); method.md section 6): a
// local scan is aligned to a larger map (a full scan, or the fused scenes of a mosaic:
// mosaic_map.h) by the pipeline's own node matching and registration, and gets its pose in the
// map's frame.
//
//   SGALIGN_ASSIGN_OR_RETURN(LocalizationResult r, Localize(pipeline, scan, map, options));
//   if (r.localized) use(r.pose);   // p_map = pose * p_scan
//
// What runs: AlignmentPipeline::Align(scan, map) for the node matches the answer reports (top-K
// candidates among the map's objects, the verified one-to-one assignment), then
// AlignmentPipeline::Register(scan, map) for the pose, both with options.registration, exactly as
// an align and a register job would. The map is much larger than the scan: most map objects have
// no counterpart in it. The pipeline's alignment score xi is normalised by the reference's object
// count (the paper's definition), so it is small for a large map whatever the scan; the scan's
// coverage below is what says how much of the scan the map explains (consistent assigned pairs /
// the scan's kept objects), and the verified overlap decision already divides by the smaller
// scene. Unmatched map objects only appear in unmatched_reference.
//
// Errors: those of Align and Register (INVALID_ARGUMENT for bad options, FAILED_PRECONDITION for
// a scene that pre-processing rejects). Thread-safety: as the pipeline's (any thread).
#pragma once

#include "sgalign/core/scene_graph.h"
#include "sgalign/core/status.h"
#include "sgalign/pipeline/pipeline.h"

namespace sgalign {

struct LocalizationResult {
  bool localized = false;                              // the registration succeeded
  Eigen::Matrix4f pose = Eigen::Matrix4f::Identity();  // scan -> map; identity when not localized
  AlignResult alignment;                               // node matching against the map
  RegistrationResult registration;                     // the pose's evidence
  int scan_objects = 0;       // kept by pre-processing (one node match each)
  int map_objects = 0;        // objects of the map as given
  float scan_coverage = 0.F;  // consistent assigned pairs / scan_objects (0 when none kept)
  double elapsed_ms = 0.0;
};

StatusOr<LocalizationResult> Localize(const AlignmentPipeline& pipeline, const SceneGraph& scan,
                                      const SceneGraph& map, const RegisterOptions& options);

}  // namespace sgalign
