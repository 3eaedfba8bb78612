// Point-cloud mosaicking (paper Sec. 4.3): place every sub-scene of a scan in the frame of one
// chosen origin sub-scene from pairwise registrations, and merge the placed clouds.
//
// CombineToOrigin follows the paper's protocol, "every scene registered to the origin": a scene
// with a successful edge to or from the origin gets that edge's transform (inverted when the edge
// points from the origin). With `allow_chaining` (the default) a scene without such an edge is
// placed through other placed scenes, breadth first, so it takes the fewest hops; among equally
// short paths the edge with the most inliers wins. Failed edges (success=false) are never used.
// Scenes that no successful path reaches are listed in `unplaced` with a null pose.
// `edges` of the result are the edges used, each oriented as given.
//
// CombineGlobal is the product's global mosaic (method.md section 6, pose_graph.h): every
// successful edge goes into a robust pose graph, but a weak one (fewer consistent object pairs
// than config.min_consistent_pairs) only where it joins no two groups of scenes that the strong
// edges hold together (pose_graph.h); `edges` of the result are those kept and `rejected_edges`
// those the cycle-consistency checks rejected and the weak ones kept out (weak_evidence), each
// with its residuals under the final poses. Failed edges are in neither. Scenes outside the
// origin's component are unplaced and carry their component's pose (component, component_poses).
//
// Errors: num_scenes < 1, an origin or an edge index outside [0, num_scenes), a self-edge, or a
// non-finite transform on a successful edge is INVALID_ARGUMENT. Pure functions; thread-safe.
#pragma once

#include <optional>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "sgalign/core/scene_graph.h"
#include "sgalign/core/status.h"
#include "sgalign/geometry/pose_graph.h"
#include "sgalign/geometry/registration_result.h"

namespace sgalign {

struct MosaicConfig {
  bool allow_chaining = true;
};

struct MosaicEdge {
  int src_index = 0;
  int ref_index = 0;
  RegistrationResult registration;
  float screening_score = 0.F;  // the pair screening's score (global mosaics), else 0
  EdgeResidual residual;        // under the final poses (CombineGlobal), else not evaluated
  // CombineGlobal: a weak edge kept out of the pose graph, as it would have joined two groups
  // (PoseGraphConfig::min_consistent_pairs); its residual is under the final poses all the same.
  bool weak_evidence = false;
};

struct MosaicResult {
  std::vector<std::optional<Eigen::Matrix4f>> poses;  // per scene; nullopt = not placed
  std::vector<int> unplaced;
  std::vector<MosaicEdge> edges;
  // CombineGlobal only (empty otherwise): the edges rejected, and per scene its component (0 =
  // the origin's) and its pose in the frame of its component's root (its lowest index).
  std::vector<MosaicEdge> rejected_edges;
  std::vector<int> component;
  std::vector<Eigen::Matrix4f> component_poses;
};

StatusOr<MosaicResult> CombineToOrigin(int num_scenes, const std::vector<MosaicEdge>& edges,
                                       int origin, const MosaicConfig& config = {});

// scene_centres: as OptimisePoseGraph's (empty: the scenes' frame origins).
StatusOr<MosaicResult> CombineGlobal(int num_scenes, const std::vector<MosaicEdge>& edges,
                                     int origin, const PoseGraphConfig& config,
                                     std::span<const Eigen::Vector3f> scene_centres = {});

// The placed scenes' clouds in the origin frame: one part per placed scene (what
// WriteColouredPartsPly colours per sub-scene), and their concatenation. `merged` has colour
// only when every part has.
struct MergedMosaic {
  PointCloud merged;
  std::vector<PointCloud> parts;
  std::vector<int> part_scene;  // scene index of each part
};

// scene_clouds[i] is scene i's cloud in its own frame; its size must equal mosaic.poses.size().
// A null cloud for a placed scene is INVALID_ARGUMENT.
StatusOr<MergedMosaic> MergeMosaic(const std::vector<const PointCloud*>& scene_clouds,
                                   const MosaicResult& mosaic);

}  // namespace sgalign
