// Voxel-grid downsampling: one point per occupied cubic voxel of edge `voxel_size` (metres), the
// centroid of the points that fall in it. Evens out the density before normals and FPFH, so
// that descriptors of the two scenes see comparable neighbourhoods (method.md section 5).
//
// The output is sorted by voxel (x, then y, then z index): deterministic and independent of the
// input order. Non-finite points are dropped. voxel_size <= 0 (or NaN) returns the finite points
// unchanged. Pure function; thread-safe.
#pragma once

#include <span>
#include <vector>

#include <Eigen/Core>

namespace sgalign {

std::vector<Eigen::Vector3f> VoxelDownsample(std::span<const Eigen::Vector3f> points,
                                             float voxel_size);

// At most `max_points` of `points`, spread over the whole list, in their order: all of them when
// there are no more than that; else the indices i * step mod n (i < max_points, step the integer
// nearest n / golden ratio^2 that is coprime to n, so no index repeats). On voxel-sorted points
// this keeps a quasi-random even spread over the surface, without a fixed stride's stripes.
// Deterministic, no random state.
std::vector<Eigen::Vector3f> SpreadSubsample(std::span<const Eigen::Vector3f> points,
                                             std::size_t max_points);

}  // namespace sgalign
