// The corners of a 3-D convex hull, two ways. Internal to the preprocess module:
// ConvexHullBarycentre() tries the project's Quickhull first and falls back to Qhull whenever
// the former reports an inconsistency; tests check that both agree.
//
// Tolerance semantics (both follow Qhull's facet merging): a point within `tolerance` of the
// hull is inside; a corner is a vertex whose incident faces lie in at least three planes that
// differ by more than the tolerance. So points on a face or an edge of the hull are not
// corners.
// Points should be centred (their mean near the origin) for the best conditioning.
//
// Thread-safety: pure functions; each call owns its state.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include <Eigen/Core>

namespace sgalign::detail {

// Quickhull (Barber, Dobkin and Huhdanpaa 1996) with tolerance-aware visibility; corner
// indices, sorted. nullopt when the input is too flat for a first tetrahedron or the
// construction meets a configuration it does not resolve (a non-simple horizon, a sliver face).
std::optional<std::vector<std::int32_t>> QuickhullCorners(std::span<const Eigen::Vector3d> points,
                                                          double tolerance);

// Qhull (reentrant libqhull_r), facets pre-merged within tolerance ("C-t"); vertex indices,
// sorted. nullopt when Qhull rejects the input (fewer than 4 points, flat, or an error).
std::optional<std::vector<std::int32_t>> QhullCorners(std::span<const Eigen::Vector3d> points,
                                                      double tolerance);

}  // namespace sgalign::detail
