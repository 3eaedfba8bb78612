#include "sgalign/geometry/mosaic.h"

#include <algorithm>

#include "sgalign/geometry/rigid_transform.h"

namespace sgalign {

StatusOr<MosaicResult> CombineToOrigin(int num_scenes, const std::vector<MosaicEdge>& edges,
                                       int origin, const MosaicConfig& config) {
  if (num_scenes < 1)
    return InvalidArgument("mosaic: num_scenes must be >= 1 (got {})", num_scenes);
  if (origin < 0 || origin >= num_scenes)
    return InvalidArgument("mosaic: origin {} outside [0, {})", origin, num_scenes);
  for (std::size_t e = 0; e < edges.size(); ++e) {
    const auto& edge = edges[e];
    if (edge.src_index < 0 || edge.src_index >= num_scenes || edge.ref_index < 0 ||
        edge.ref_index >= num_scenes)
      return InvalidArgument("mosaic: edge {} ({} -> {}) has a scene index outside [0, {})", e,
                             edge.src_index, edge.ref_index, num_scenes);
    if (edge.src_index == edge.ref_index)
      return InvalidArgument("mosaic: edge {} joins scene {} to itself", e, edge.src_index);
    if (edge.registration.success && !edge.registration.transform.allFinite())
      return InvalidArgument("mosaic: edge {} ({} -> {}) has a non-finite transform", e,
                             edge.src_index, edge.ref_index);
  }

  const auto n = static_cast<std::size_t>(num_scenes);
  MosaicResult result;
  result.poses.assign(n, std::nullopt);
  result.poses[static_cast<std::size_t>(origin)] = Eigen::Matrix4f::Identity();

  // Breadth first from the origin; one level at a time, so every scene takes the fewest hops.
  std::vector<int> frontier = {origin};
  while (!frontier.empty()) {
    std::vector<int> best_edge(n, -1);  // per unplaced scene, the best edge into the frontier
    for (std::size_t e = 0; e < edges.size(); ++e) {
      const auto& edge = edges[e];
      if (!edge.registration.success) continue;
      for (int placed : frontier) {
        int other = -1;
        if (edge.ref_index == placed) other = edge.src_index;
        if (edge.src_index == placed) other = edge.ref_index;
        if (other < 0 || result.poses[static_cast<std::size_t>(other)]) continue;
        int& b = best_edge[static_cast<std::size_t>(other)];
        if (b < 0 ||
            edge.registration.inliers > edges[static_cast<std::size_t>(b)].registration.inliers)
          b = static_cast<int>(e);
      }
    }
    std::vector<int> next;
    for (std::size_t s = 0; s < n; ++s) {
      if (best_edge[s] < 0) continue;
      const auto& edge = edges[static_cast<std::size_t>(best_edge[s])];
      const Eigen::Matrix4f& t = edge.registration.transform;  // src frame -> ref frame
      if (edge.src_index == static_cast<int>(s)) {
        result.poses[s] = *result.poses[static_cast<std::size_t>(edge.ref_index)] * t;
      } else {
        result.poses[s] =
            *result.poses[static_cast<std::size_t>(edge.src_index)] * InverseRigidTransform(t);
      }
      result.edges.push_back(edge);
      next.push_back(static_cast<int>(s));
    }
    if (!config.allow_chaining) break;
    frontier = std::move(next);
  }
  for (std::size_t s = 0; s < n; ++s)
    if (!result.poses[s]) result.unplaced.push_back(static_cast<int>(s));
  return result;
}

StatusOr<MosaicResult> CombineGlobal(int num_scenes, const std::vector<MosaicEdge>& edges,
                                     int origin, const PoseGraphConfig& config,
                                     std::span<const Eigen::Vector3f> scene_centres) {
  std::vector<PoseGraphEdge> graph;
  std::vector<std::size_t> used;  // the MosaicEdge of each graph edge
  for (std::size_t e = 0; e < edges.size(); ++e) {
    const MosaicEdge& edge = edges[e];
    if (!edge.registration.success) continue;
    const float weight = static_cast<float>(std::max(1, edge.registration.inliers));
    graph.push_back({edge.src_index, edge.ref_index, edge.registration.transform, weight});
    used.push_back(e);
  }
  SGALIGN_ASSIGN_OR_RETURN(PoseGraphResult solved,
                           OptimisePoseGraph(num_scenes, graph, origin, config, scene_centres));
  MosaicResult result;
  result.poses = std::move(solved.poses);
  for (int s = 0; s < num_scenes; ++s)
    if (!result.poses[static_cast<std::size_t>(s)]) result.unplaced.push_back(s);
  for (std::size_t g = 0; g < graph.size(); ++g) {
    MosaicEdge edge = edges[used[g]];
    edge.residual = solved.residuals[g];
    (solved.kept[g] ? result.edges : result.rejected_edges).push_back(std::move(edge));
  }
  result.component = std::move(solved.component);
  result.component_poses = std::move(solved.component_poses);
  return result;
}

StatusOr<MergedMosaic> MergeMosaic(const std::vector<const PointCloud*>& scene_clouds,
                                   const MosaicResult& mosaic) {
  if (scene_clouds.size() != mosaic.poses.size())
    return InvalidArgument("mosaic merge: {} clouds for {} scene poses", scene_clouds.size(),
                           mosaic.poses.size());
  for (std::size_t s = 0; s < scene_clouds.size(); ++s)
    if (mosaic.poses[s] && scene_clouds[s] == nullptr)
      return InvalidArgument("mosaic merge: scene {} is placed but its cloud is null", s);
  MergedMosaic out;
  bool all_colour = true;
  std::size_t total = 0;
  for (std::size_t s = 0; s < scene_clouds.size(); ++s) {
    if (!mosaic.poses[s]) continue;
    out.parts.push_back(TransformCloud(*mosaic.poses[s], *scene_clouds[s]));
    out.part_scene.push_back(static_cast<int>(s));
    all_colour = all_colour && out.parts.back().has_color();
    total += out.parts.back().size();
  }
  out.merged.xyz.reserve(total);
  for (const auto& part : out.parts) {
    out.merged.xyz.insert(out.merged.xyz.end(), part.xyz.begin(), part.xyz.end());
    if (all_colour) out.merged.rgb.insert(out.merged.rgb.end(), part.rgb.begin(), part.rgb.end());
  }
  if (out.parts.empty() || !all_colour) out.merged.rgb.clear();
  return out;
}

}  // namespace sgalign
