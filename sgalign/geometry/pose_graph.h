// Global mosaicking (method.md section 6): every scene placed from all pairwise registrations
// at once by a robust pose-graph optimisation, with cycle-consistency checks so that a wrong
// edge is rejected rather than averaged in.
//
// Scene i has a pose P_i (scene frame -> map frame). An edge i -> j carries the registration
// T_ij (p_j = T_ij p_i, source i to reference j); it agrees with the poses when
// P_j^-1 P_i = T_ij. Residuals of an edge: rotation = geodesic angle between P_j^-1 P_i and
// T_ij (degrees); translation = the distance between where the two move the source scene's
// centre (metres), so the figure does not grow with the distance of a frame origin from its
// points.
//
// The method, in order:
//  0. Cycle consistency on short loops: an edge that closes a loop i -> j -> k -> i with two
//     other edges, the composition the identity within 1.5 times the bounds, or failing that a
//     loop of four within 2 times the bounds, is trusted (a wrong edge would need a second wrong
//     edge that cancels it).
//  1. Consistent growth: from a root, scenes are placed one at a time. For an unplaced scene,
//     each edge to a placed scene proposes a pose (only its trusted edges when it has any to the
//     placed scenes); the proposals that agree (within the residual bounds) form clusters, and
//     the scene with the largest agreeing cluster is placed next (trusted proposals first; ties:
//     more inliers, lower index), so a scene seen through loops is placed before one seen by a
//     single edge. Then every scene votes again with all its placed neighbours: one placed early
//     by a single wrong edge moves to the pose a larger agreeing cluster gives it (until nothing
//     moves), and every edge is kept or rejected by its agreement with the poses (a rejected
//     edge: the chain through the trusted edges disagrees with it).
//  2. A Ceres least-squares optimisation over the kept edges with a robust (Cauchy) loss, one
//     pose fixed per connected component: 4-DoF by default (yaw about gravity, z, and the
//     translation; each scene's tilt stays the one growth gave it), 6-DoF as an option.
//  3. Every edge is checked against the optimised poses: a kept edge past the bounds is
//     rejected, a rejected one within them kept again; then 2 again, until nothing changes or
//     max_rounds.
//  Before 0 (CombineGlobal, mosaic.h): a registration with fewer than min_consistent_pairs
//     consistent object pairs is a weak edge, which may not join two groups of scenes.
//  4. A kept edge that no loop verifies and that alone joins two groups of more than
//     max_unverified_attach scenes each is rejected: one look-alike registration between two
//     rooms would otherwise put both in one frame, and nothing could tell.
// Every scene connected to the origin through kept edges is placed, in the origin's frame.
// Other components are reported with their poses in the frame of their own root (their lowest
// scene index): a client can mosaic them on their own.
//
// Errors: num_scenes < 1, an origin or an edge index outside [0, num_scenes), a self-edge, a
// non-finite transform, centres of the wrong size, an invalid config: INVALID_ARGUMENT; a
// failed solve: INTERNAL. Pure function; thread-safe.
#pragma once

#include <optional>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "sgalign/core/status.h"

namespace sgalign {

enum class PoseGraphModel {
  kYawTranslation,  // 4-DoF: yaw about gravity (z) + translation; tilt fixed per scene
  kRigid,           // 6-DoF: any rotation + translation
};

struct PoseGraphConfig {
  PoseGraphModel model = PoseGraphModel::kYawTranslation;
  // An edge agrees with the poses (or two proposals with each other) when both residuals are
  // within these bounds. Chosen on the validation split (docs/mosaicking.md).
  float max_translation_residual = 0.25F;  // metres, at the source scene's centre
  float max_rotation_residual_deg = 5.F;
  // The scale of the residuals in the optimisation, and where the Cauchy loss starts to
  // down-weight an edge (in units of these scales).
  float translation_sigma = 0.05F;  // metres
  float rotation_sigma_deg = 1.F;
  float loss_scale = 3.F;
  int max_rounds = 5;        // optimise / re-check rounds, >= 1
  int max_iterations = 100;  // Ceres iterations per round, >= 1
  // A kept edge on no consistent loop that alone joins two groups of scenes is rejected unless
  // one group has at most this many scenes (1: a single scene may hang by one unverified edge;
  // two groups never share a frame on one; a large value turns the cut off).
  int max_unverified_attach = 1;
  // CombineGlobal (mosaic.h) only: a successful registration with fewer consistent object
  // pairs than this (ConsistentPairs, registration_result.h) is a weak edge. The strong edges
  // are solved first; a weak edge never joins two of the groups whose strong edges that graph
  // keeps, unless one is small (at most max_unverified_attach scenes, grown as weak edges join
  // it): it enters within a group, or where it attaches a small group to another, but not from
  // a small group whose weak edges lead to two larger groups (mosaic.cpp). A batch's
  // candidate pairs are mostly pairs of different places, where rooms whose walls and floor
  // fit each other register on a few structural pairs and agree with each other, so an edge
  // found by screening needs more evidence than a pair the caller says overlaps (as a loop
  // closure needs more inliers than tracking). 0 = every edge strong. Chosen on validation
  // (docs/mosaicking.md, "Edges between rooms").
  int min_consistent_pairs = 7;
};

Status ValidatePoseGraphConfig(const PoseGraphConfig& config);

struct PoseGraphEdge {
  int src_index = 0;
  int ref_index = 0;
  Eigen::Matrix4f transform = Eigen::Matrix4f::Identity();  // p_ref = T p_src
  float weight = 1.F;  // ranks equal-sized clusters in growth (e.g. the registration's inliers)
};

struct EdgeResidual {
  bool evaluated = false;  // both ends have poses in one frame (else the figures are 0)
  float translation_m = 0.F;
  float rotation_deg = 0.F;
};

struct PoseGraphResult {
  // Per scene: the pose in the origin's frame; nullopt outside the origin's component.
  std::vector<std::optional<Eigen::Matrix4f>> poses;
  // Per scene: its connected component over the kept edges, 0 = the origin's, then numbered by
  // their lowest scene index; and its pose in the frame of its component's root.
  std::vector<int> component;
  std::vector<Eigen::Matrix4f> component_poses;
  std::vector<bool> kept;               // per input edge
  std::vector<EdgeResidual> residuals;  // per input edge, under the final poses
  int rounds = 0;                       // optimisation rounds run
  int iterations = 0;                   // Ceres iterations, all rounds
  double final_cost = 0.0;              // of the last round
};

// scene_centres: per scene, a point of the scene in its own frame (the mean of its points) for
// the translation residuals; empty = every scene's frame origin.
StatusOr<PoseGraphResult> OptimisePoseGraph(int num_scenes, std::span<const PoseGraphEdge> edges,
                                            int origin, const PoseGraphConfig& config,
                                            std::span<const Eigen::Vector3f> scene_centres = {});

// The residuals of an edge under two poses (scene frame -> a common frame).
EdgeResidual EdgeResidualUnder(const Eigen::Matrix4d& src_pose, const Eigen::Matrix4d& ref_pose,
                               const Eigen::Matrix4d& transform, const Eigen::Vector3d& src_centre);

}  // namespace sgalign
