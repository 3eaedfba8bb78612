#include "sgalign/pipeline/localization.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "sgalign/core/point_kdtree.h"
#include "sgalign/geometry/icp.h"
#include "sgalign/geometry/voxel_downsample.h"

namespace sgalign {
namespace {

using Clock = std::chrono::steady_clock;

double MillisecondsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

Status ValidateRefinement(const MapRefinementConfig& c) {
  if (c.schedule.empty() && c.enabled) {
    return InvalidArgument("localize: the map refinement's schedule is empty");
  }
  for (float d : c.schedule) {
    if (!(std::isfinite(d) && d > 0.F)) {
      return InvalidArgument("localize: refinement distance {} must be a finite number > 0", d);
    }
  }
  if (std::isnan(c.run_below_fitness)) {
    return InvalidArgument("localize: refinement run_below_fitness is not a number");
  }
  if (!(std::isfinite(c.inlier_distance) && c.inlier_distance > 0.F)) {
    return InvalidArgument("localize: refinement inlier_distance {} must be > 0",
                           c.inlier_distance);
  }
  if (!(c.min_gain >= 0.F && c.min_gain <= 1.F) ||
      !(c.min_fitness >= 0.F && c.min_fitness <= 1.F)) {
    return InvalidArgument("localize: refinement min_gain {} and min_fitness {} must be in [0, 1]",
                           c.min_gain, c.min_fitness);
  }
  return Status::Ok();
}

std::vector<Eigen::Vector3f> ObjectPoints(const SceneGraph& scene) {
  std::vector<Eigen::Vector3f> points;
  points.reserve(scene.TotalObjectPoints());
  for (const SceneObject& o : scene.objects) {
    points.insert(points.end(), o.points.xyz.begin(), o.points.xyz.end());
  }
  return points;
}

// The refinement of MapRefinementConfig on `result` (scenes with points only).
void RefineOnMap(const SceneGraph& scan, const SceneGraph& map, const MapRefinementConfig& config,
                 float registration_min_fitness, LocalizationResult* result) {
  const Clock::time_point start = Clock::now();
  const std::vector<Eigen::Vector3f> scan_points = ObjectPoints(scan);
  const std::vector<Eigen::Vector3f> map_points = ObjectPoints(map);
  if (scan_points.empty() || map_points.empty()) return;
  // The fitness is judged on clouds of an even density (2 cm voxels on both sides).
  const float judge_voxel = 0.02F;
  const std::vector<Eigen::Vector3f> scan_judged = VoxelDownsample(scan_points, judge_voxel);
  const PointKdTree map_tree(VoxelDownsample(map_points, judge_voxel));
  const auto fitness = [&](const Eigen::Matrix4f& t) {
    return EvaluateAlignment(scan_judged, map_tree, t, config.inlier_distance).fitness;
  };
  const RegistrationResult& reg = result->registration;
  result->registration_map_fitness = reg.success ? fitness(reg.transform) : 0.F;
  result->map_fitness = result->registration_map_fitness;
  if (reg.success && result->registration_map_fitness >= config.run_below_fitness) {
    result->refine_ms = MillisecondsSince(start);
    return;
  }

  std::vector<Eigen::Matrix4f> starts;
  if (reg.success) starts.push_back(reg.transform);
  if (result->alignment.verified) starts.push_back(result->alignment.coarse_transform);
  float best_fitness = -1.F;
  Eigen::Matrix4f best = Eigen::Matrix4f::Identity();
  for (const Eigen::Matrix4f& initial : starts) {
    Eigen::Matrix4f t = initial;
    for (float d : config.schedule) {
      IcpConfig icp;
      icp.max_correspondence_distance = d;
      icp.voxel_size = std::max(judge_voxel, d / 10.F);
      t = RefinePointToPlane(scan_points, map_points, t, icp).transform;
    }
    const float f = fitness(t);
    if (f > best_fitness) {
      best_fitness = f;
      best = t;
    }
  }
  result->refinement_ran = !starts.empty();
  if (result->refinement_ran) {
    result->refined_pose = best;
    result->refined_fitness = best_fitness;
  }
  const bool better =
      best_fitness >= std::max(config.min_fitness, registration_min_fitness) &&
      (!reg.success || best_fitness > result->registration_map_fitness + config.min_gain);
  if (!starts.empty() && better) {
    result->map_refined = true;
    result->localized = true;
    result->pose = best;
    result->map_fitness = best_fitness;
  }
  result->refine_ms = MillisecondsSince(start);
}

}  // namespace

StatusOr<LocalizationResult> Localize(const AlignmentPipeline& pipeline, const SceneGraph& scan,
                                      const SceneGraph& map, const LocalizeOptions& options) {
  if (options.top_k < 0) {
    return InvalidArgument("localize: top_k {} must be >= 0 (0: the registration's)",
                           options.top_k);
  }
  SGALIGN_RETURN_IF_ERROR(ValidateRefinement(options.refinement));
  const Clock::time_point start = Clock::now();
  LocalizationResult out;
  AlignOptions ranking = options.registration.align;
  if (options.top_k > 0) ranking.top_k = options.top_k;
  SGALIGN_ASSIGN_OR_RETURN(out.alignment, pipeline.Align(scan, map, ranking));
  SGALIGN_ASSIGN_OR_RETURN(out.registration, pipeline.Register(scan, map, options.registration));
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
  if (options.refinement.enabled && !scan.IsGraphOnly() && !map.IsGraphOnly()) {
    RefineOnMap(scan, map, options.refinement, options.registration.min_fitness, &out);
  }
  out.elapsed_ms = MillisecondsSince(start);
  return out;
}

}  // namespace sgalign
