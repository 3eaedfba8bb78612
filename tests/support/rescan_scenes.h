// A furnished room scanned twice, for the change-detection tests: the reference scan and a
// rescan sampled independently, the rescan in its own frame, with known changes by object id:
// 1 floor, 2 wall, 3 table, 5 cabinet unchanged; 4 (an L-shaped "sofa", no symmetry) moved;
// 6 (a box) removed; 7 relabelled "pillow" -> "cushion"; 9 (a bag) added.
//
// Deterministic for given seeds. Values only.
#pragma once

#include <cstdint>

#include <Eigen/Core>

#include "sgalign/core/scene_graph.h"

namespace sgalign {

struct SyntheticRescan {
  SceneGraph reference;
  SceneGraph rescan;  // in its own frame
  Eigen::Matrix4f rescan_to_reference = Eigen::Matrix4f::Identity();
  Eigen::Matrix4f motion = Eigen::Matrix4f::Identity();    // object 4, reference frame
  Eigen::Vector3f moved_centre = Eigen::Vector3f::Zero();  // object 4's centre before
};

// The rescan expressed by `rescan_to_reference` (p_reference = T p_rescan); object 4 is turned
// by `yaw` (radians) about its centre and pushed by `shift` (metres, the reference frame).
SyntheticRescan MakeSyntheticRescan(
    const Eigen::Matrix4f& rescan_to_reference, std::uint64_t reference_seed = 11,
    std::uint64_t rescan_seed = 12,
    const Eigen::Vector3f& shift = Eigen::Vector3f(-0.7F, 0.55F, 0.F), float yaw = 0.6F);

// The room of the reference scan (no change), sampled with `seed`, in the reference frame.
SceneGraph MakeSyntheticRescanRoom(std::uint64_t seed);

// The graph with every point moved by `transform`.
SceneGraph MovedSceneGraph(SceneGraph graph, const Eigen::Matrix4f& transform);

}  // namespace sgalign
