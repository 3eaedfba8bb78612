// Barycentre of an object's convex hull, method.md section 2: "barycentre c_i of each object =
// mean of the vertices of the convex hull of its points" (the structure encoder's input).
//
// Full-dimensional inputs: the hull's corners from the project's Quickhull, or from Qhull
// (reentrant libqhull_r) where Quickhull meets a configuration it does not resolve; both merge
// facets within the tolerance, so points on a face or an edge of the hull are not corners
// (hull_corners.h). Degenerate inputs have a defined answer, never an abort, chosen by the
// spread of the points along their principal axes:
// - all points equal (within tolerance): that point;
// - collinear: the mean of the two extreme points along the line;
// - coplanar (also: Qhull refuses a very flat input): the mean of the vertices of the 2-D
//   convex hull in the plane (strict corners only);
// - otherwise: the mean of the 3-D hull vertices.
// The tolerance is 1e-5 of the largest extent (10 um for a 1 m object), relative to the object
// only: exactly translated points give the same barycentre, translated. Duplicate points are
// fine in every case (a duplicated vertex counts once). Note that a mean of hull vertices is
// sensitive by nature: one point more or less on the hull moves it by about size / vertices.
//
// Thread-safety: pure function; each call owns its Qhull state.
#pragma once

#include <span>

#include <Eigen/Core>

#include "sgalign/core/status.h"

namespace sgalign {

enum class HullShape { kPoint, kSegment, kPolygon, kPolyhedron };

struct HullBarycentre {
  Eigen::Vector3f barycentre = Eigen::Vector3f::Zero();
  HullShape shape = HullShape::kPoint;
  int num_vertices = 0;  // vertices averaged
};

// INVALID_ARGUMENT when points is empty or holds a non-finite coordinate.
StatusOr<HullBarycentre> ConvexHullBarycentre(std::span<const Eigen::Vector3f> points);

}  // namespace sgalign
