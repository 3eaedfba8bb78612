#include "sgalign/pipeline/localization.h"

#include <chrono>

namespace sgalign {

StatusOr<LocalizationResult> Localize(const AlignmentPipeline& pipeline, const SceneGraph& scan,
                                      const SceneGraph& map, const RegisterOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  LocalizationResult out;
  SGALIGN_ASSIGN_OR_RETURN(out.alignment, pipeline.Align(scan, map, options.align));
  SGALIGN_ASSIGN_OR_RETURN(out.registration, pipeline.Register(scan, map, options));
  out.localized = out.registration.success;
  if (out.localized) out.pose = out.registration.transform;
  out.scan_objects = static_cast<int>(out.alignment.matches.size());
  out.map_objects = static_cast<int>(map.objects.size());
  int consistent = 0;
  for (const AssignedMatch& a : out.alignment.assignment) {
    if (a.consistent) ++consistent;
  }
  if (out.scan_objects > 0) {
    out.scan_coverage = static_cast<float>(consistent) / static_cast<float>(out.scan_objects);
  }
  out.elapsed_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return out;
}

}  // namespace sgalign
