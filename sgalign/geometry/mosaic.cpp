#include "sgalign/geometry/mosaic.h"

#include <algorithm>
#include <numeric>

#include "sgalign/geometry/rigid_transform.h"

namespace sgalign {

namespace {

// The errors both combinations report (mosaic.h).
Status CheckEdges(int num_scenes, const std::vector<MosaicEdge>& edges, int origin) {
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
  return Status::Ok();
}

bool Strong(const MosaicEdge& edge, const PoseGraphConfig& config) {
  return edge.registration.success &&
         ConsistentPairs(edge.registration) >= config.min_consistent_pairs;
}

// The weak edges (successful, fewer than min_consistent_pairs consistent object pairs) that may
// enter the pose graph, given the groups the strong edges form (`group`: per scene, its group's
// id; `size`: per group id, its scenes). A group is small with at most max_unverified_attach
// scenes. A weak edge never joins two groups that are not small: taken in order of more
// consistent pairs (then more inliers, then input order), it enters where its ends are in one
// group already, or where one of the two (grown) groups is small, which it then joins; but a
// small group whose weak edges lead to two groups that are not small is ambiguous, and none of
// its weak edges enters.
std::vector<bool> AdmittedWeakEdges(const std::vector<MosaicEdge>& edges,
                                    const PoseGraphConfig& config, const std::vector<int>& group,
                                    const std::vector<int>& size) {
  const auto small = [&](int g) {
    return size[static_cast<std::size_t>(g)] <= config.max_unverified_attach;
  };
  std::vector<std::size_t> weak;
  for (std::size_t e = 0; e < edges.size(); ++e)
    if (edges[e].registration.success && !Strong(edges[e], config)) weak.push_back(e);
  const auto groups_of = [&](std::size_t e) {
    return std::pair{group[static_cast<std::size_t>(edges[e].src_index)],
                     group[static_cast<std::size_t>(edges[e].ref_index)]};
  };
  // Per small group: the one large group its weak edges lead to (-1: none), -2 for two.
  std::vector<int> leads_to(size.size(), -1);
  const auto note = [&](int from, int to) {
    if (!small(from) || small(to)) return;
    int& t = leads_to[static_cast<std::size_t>(from)];
    t = (t == -1 || t == to) ? to : -2;
  };
  for (std::size_t e : weak) {
    const auto [a, b] = groups_of(e);
    if (a == b) continue;
    note(a, b);
    note(b, a);
  }
  std::stable_sort(weak.begin(), weak.end(), [&](std::size_t a, std::size_t b) {
    const int pa = ConsistentPairs(edges[a].registration);
    const int pb = ConsistentPairs(edges[b].registration);
    if (pa != pb) return pa > pb;
    return edges[a].registration.inliers > edges[b].registration.inliers;
  });
  // Union-find over the groups as weak edges join them.
  std::vector<int> parent(size.size());
  std::iota(parent.begin(), parent.end(), 0);
  std::vector<int> grown = size;
  const auto find = [&](int a) {
    while (parent[static_cast<std::size_t>(a)] != a) a = parent[static_cast<std::size_t>(a)];
    return a;
  };
  std::vector<bool> admitted(edges.size(), false);
  for (std::size_t e : weak) {
    const auto [ga, gb] = groups_of(e);
    if (leads_to[static_cast<std::size_t>(ga)] == -2 ||
        leads_to[static_cast<std::size_t>(gb)] == -2)
      continue;
    const int a = find(ga);
    const int b = find(gb);
    if (a != b) {
      if (std::min(grown[static_cast<std::size_t>(a)], grown[static_cast<std::size_t>(b)]) >
          config.max_unverified_attach)
        continue;
      parent[static_cast<std::size_t>(b)] = a;
      grown[static_cast<std::size_t>(a)] += grown[static_cast<std::size_t>(b)];
    }
    admitted[e] = true;
  }
  return admitted;
}

// The pose graph over the edges `use` marks.
StatusOr<PoseGraphResult> Solve(int num_scenes, const std::vector<MosaicEdge>& edges,
                                const std::vector<bool>& use, int origin,
                                const PoseGraphConfig& config,
                                std::span<const Eigen::Vector3f> scene_centres,
                                std::vector<std::size_t>* used) {
  std::vector<PoseGraphEdge> graph;
  used->clear();
  for (std::size_t e = 0; e < edges.size(); ++e) {
    if (!use[e]) continue;
    const MosaicEdge& edge = edges[e];
    const float weight = static_cast<float>(std::max(1, edge.registration.inliers));
    graph.push_back({edge.src_index, edge.ref_index, edge.registration.transform, weight});
    used->push_back(e);
  }
  return OptimisePoseGraph(num_scenes, graph, origin, config, scene_centres);
}

}  // namespace

StatusOr<MosaicResult> CombineToOrigin(int num_scenes, const std::vector<MosaicEdge>& edges,
                                       int origin, const MosaicConfig& config) {
  SGALIGN_RETURN_IF_ERROR(CheckEdges(num_scenes, edges, origin));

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
  SGALIGN_RETURN_IF_ERROR(CheckEdges(num_scenes, edges, origin));
  SGALIGN_RETURN_IF_ERROR(ValidatePoseGraphConfig(config));
  // The strong edges first; where there are weak ones, the groups are the components of the
  // strong edges that graph keeps, and the admitted weak edges join them in a second solve.
  std::vector<bool> use(edges.size());
  bool any_weak = false;
  for (std::size_t e = 0; e < edges.size(); ++e) {
    use[e] = Strong(edges[e], config);
    any_weak = any_weak || (edges[e].registration.success && !use[e]);
  }
  std::vector<std::size_t> used;  // the MosaicEdge of each graph edge
  SGALIGN_ASSIGN_OR_RETURN(PoseGraphResult solved,
                           Solve(num_scenes, edges, use, origin, config, scene_centres, &used));
  if (any_weak) {
    std::vector<int> size(static_cast<std::size_t>(num_scenes), 0);
    for (int c : solved.component) ++size[static_cast<std::size_t>(c)];
    const std::vector<bool> weak = AdmittedWeakEdges(edges, config, solved.component, size);
    for (std::size_t e = 0; e < edges.size(); ++e) use[e] = use[e] || weak[e];
    SGALIGN_ASSIGN_OR_RETURN(solved,
                             Solve(num_scenes, edges, use, origin, config, scene_centres, &used));
  }
  std::vector<std::size_t> weak;  // successful, but not admitted
  for (std::size_t e = 0; e < edges.size(); ++e)
    if (edges[e].registration.success && !use[e]) weak.push_back(e);
  MosaicResult result;
  result.poses = std::move(solved.poses);
  for (int s = 0; s < num_scenes; ++s)
    if (!result.poses[static_cast<std::size_t>(s)]) result.unplaced.push_back(s);
  for (std::size_t g = 0; g < used.size(); ++g) {
    MosaicEdge edge = edges[used[g]];
    edge.residual = solved.residuals[g];
    (solved.kept[g] ? result.edges : result.rejected_edges).push_back(std::move(edge));
  }
  result.component = std::move(solved.component);
  result.component_poses = std::move(solved.component_poses);
  for (std::size_t e : weak) {
    MosaicEdge edge = edges[e];
    edge.weak_evidence = true;
    const auto src = static_cast<std::size_t>(edge.src_index);
    const auto ref = static_cast<std::size_t>(edge.ref_index);
    if (result.component[src] == result.component[ref]) {
      const Eigen::Vector3f centre =
          scene_centres.empty() ? Eigen::Vector3f::Zero() : scene_centres[src];
      edge.residual = EdgeResidualUnder(
          result.component_poses[src].cast<double>(), result.component_poses[ref].cast<double>(),
          edge.registration.transform.cast<double>(), centre.cast<double>());
    }
    result.rejected_edges.push_back(std::move(edge));
  }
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
