// Optional ICP refinement of a registration (method.md section 5, "optional ICP refinement"):
// point-to-plane ICP (Chen and Medioni 1992) with nanoflann nearest neighbours, and the fitness
// and RMSE every registration result reports.
//
// Pure functions; thread-safe.
#pragma once

#include <span>
#include <vector>

#include <Eigen/Core>

#include "sgalign/core/point_kdtree.h"

namespace sgalign {

struct IcpConfig {
  int max_iterations = 30;
  // Pairs farther apart than this are ignored: twice the RANSAC inlier threshold, so ICP only
  // polishes a transform RANSAC already found and cannot slide onto a different surface.
  float max_correspondence_distance = 0.06F;
  float voxel_size = 0.02F;    // both clouds are downsampled first; <= 0 keeps every point
  int normal_neighbours = 12;  // k of the PCA normals of the reference
  double convergence_delta =
      1e-6;  // stop when |rotation update| (rad) + |translation update| (m) < this
};

struct IcpResult {
  Eigen::Matrix4f transform = Eigen::Matrix4f::Identity();
  int iterations = 0;
  bool converged = false;
  int pairs = 0;  // point pairs used in the last iteration
};

// Unoriented PCA normals of the tree's points from their k nearest neighbours (point-to-plane
// needs no orientation); zero where fewer than 3 neighbours exist.
std::vector<Eigen::Vector3f> PcaNormals(const PointKdTree& tree, int k);
// The same at the points `at`, from their k nearest neighbours in `surface` (e.g. a subsample's
// normals from the cloud it was drawn from).
std::vector<Eigen::Vector3f> PcaNormalsAt(std::span<const Eigen::Vector3f> at,
                                          const PointKdTree& surface, int k);

// Refines `initial` (mapping src into ref). Fewer than 6 usable pairs in an iteration stops the
// refinement and returns the transform reached so far (`initial` at worst).
IcpResult RefinePointToPlane(std::span<const Eigen::Vector3f> src,
                             std::span<const Eigen::Vector3f> ref, const Eigen::Matrix4f& initial,
                             const IcpConfig& config);

// Quality of an alignment, as Open3D defines it: fitness = fraction of source points whose nearest
// reference point after `transform` lies closer than `threshold`; rmse = RMS distance of those
// pairs (0 when there are none).
struct AlignmentQuality {
  float fitness = 0.F;
  float rmse = 0.F;
  int matched = 0;
};
AlignmentQuality EvaluateAlignment(std::span<const Eigen::Vector3f> src, const PointKdTree& ref,
                                   const Eigen::Matrix4f& transform, float threshold);

}  // namespace sgalign
