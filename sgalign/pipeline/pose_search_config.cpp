#include "sgalign/pipeline/pose_search.h"

namespace sgalign {

Status ValidatePoseSearchConfig(const PoseSearchConfig& c) {
  if (c.hypotheses < 1 || c.hypotheses > 8) {
    return InvalidArgument("pose search: hypotheses {} is outside 1..8", c.hypotheses);
  }
  if (!(c.fine_distance > 0.F) || !(c.coarse_distance >= c.fine_distance) ||
      !(c.coarse_distance <= 2.F)) {
    return InvalidArgument(
        "pose search: ICP distances need 0 < fine_distance ({}) <= coarse_distance ({}) <= 2 m",
        c.fine_distance, c.coarse_distance);
  }
  if (c.points_per_object < 4 || c.points_per_object > 1024) {
    return InvalidArgument("pose search: points_per_object {} is outside 4..1024",
                           c.points_per_object);
  }
  if (!(c.max_tilt >= 0.F && c.max_tilt <= 0.5F)) {
    return InvalidArgument("pose search: max_tilt {} is outside 0..0.5 rad", c.max_tilt);
  }
  if (c.yaw_steps < 1 || c.yaw_steps > 72) {
    return InvalidArgument("pose search: yaw_steps {} is outside 1..72", c.yaw_steps);
  }
  if (c.screening_stride < 1 || c.screening_stride > 16) {
    return InvalidArgument("pose search: screening_stride {} is outside 1..16", c.screening_stride);
  }
  return Status::Ok();
}

}  // namespace sgalign
