#include "sgalign/preprocess/convex_hull.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <vector>

#include <Eigen/Eigenvalues>

#include "sgalign/preprocess/hull_corners.h"

namespace sgalign {
namespace {

constexpr double kRelativeTolerance = 1e-5;

struct PrincipalFrame {
  Eigen::Vector3d mean;
  Eigen::Matrix3d axes;          // columns: principal directions, largest spread first
  Eigen::Vector3d extent;        // max - min of the projections on each axis
  Eigen::Vector3d min_projection;
  Eigen::Index min_index0 = 0;   // extreme points along the first axis
  Eigen::Index max_index0 = 0;
};

PrincipalFrame PrincipalAxes(std::span<const Eigen::Vector3f> points) {
  PrincipalFrame f;
  f.mean.setZero();
  for (const auto& p : points) f.mean += p.cast<double>();
  f.mean /= static_cast<double>(points.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : points) {
    const Eigen::Vector3d d = p.cast<double>() - f.mean;
    cov.noalias() += d * d.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(cov);
  // Eigenvalues come in increasing order: reverse so that column 0 spreads most.
  const Eigen::Matrix3d v = solver.eigenvectors();
  f.axes << v.col(2), v.col(1), v.col(0);

  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -lo;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3d q = f.axes.transpose() * (points[i].cast<double>() - f.mean);
    if (q[0] < lo[0]) f.min_index0 = static_cast<Eigen::Index>(i);
    if (q[0] > hi[0]) f.max_index0 = static_cast<Eigen::Index>(i);
    lo = lo.cwiseMin(q);
    hi = hi.cwiseMax(q);
  }
  f.extent = hi - lo;
  f.min_projection = lo;
  return f;
}

double Cross(const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}

// Mean of the strict corners of the 2-D hull of the points projected on the frame's first two
// axes (Andrew's monotone chain). A point within `tolerance` of the line through its neighbours
// on the chain is not a corner, nor is a duplicate.
HullBarycentre PolygonBarycentre(std::span<const Eigen::Vector3f> points,
                                 const PrincipalFrame& frame, double tolerance) {
  struct Projected {
    Eigen::Vector2d q;
    std::size_t index;
  };
  std::vector<Projected> pts(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3d q = frame.axes.transpose() * (points[i].cast<double>() - frame.mean);
    pts[i] = {Eigen::Vector2d(q[0], q[1]), i};
  }
  std::sort(pts.begin(), pts.end(), [](const Projected& a, const Projected& b) {
    if (a.q.x() != b.q.x()) return a.q.x() < b.q.x();
    if (a.q.y() != b.q.y()) return a.q.y() < b.q.y();
    return a.index < b.index;
  });
  std::vector<const Projected*> hull(2 * pts.size());
  // hull[k - 1] is no corner when it lies within tolerance of the segment hull[k - 2] -> p, or
  // right of it: cross / |p - hull[k - 2]| is its signed distance from that line.
  auto not_a_corner = [&](std::size_t k, const Projected& p) {
    const Eigen::Vector2d& o = hull[k - 2]->q;
    return Cross(o, hull[k - 1]->q, p.q) <= tolerance * (p.q - o).norm();
  };
  std::size_t k = 0;
  for (const Projected& p : pts) {  // lower chain
    while (k >= 2 && not_a_corner(k, p)) --k;
    hull[k++] = &p;
  }
  for (std::size_t i = pts.size() - 1, lower = k + 1; i-- > 0;) {  // upper chain
    const Projected& p = pts[i];
    while (k >= lower && not_a_corner(k, p)) --k;
    hull[k++] = &p;
  }
  // The chain ends where it started; a single distinct point gives k == 1.
  const std::size_t corners = k > 1 ? k - 1 : 1;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < corners; ++i) sum += points[hull[i]->index].cast<double>();
  HullBarycentre out;
  out.barycentre = (sum / static_cast<double>(corners)).cast<float>();
  out.num_vertices = static_cast<int>(corners);
  out.shape = corners >= 3 ? HullShape::kPolygon
                           : (corners == 2 ? HullShape::kSegment : HullShape::kPoint);
  return out;
}

// Mean of the 3-D hull corners: the project's Quickhull, or Qhull where it gives up; nullopt
// when neither finds a solid (the input is flatter than the tolerance).
std::optional<HullBarycentre> PolyhedronBarycentre(std::span<const Eigen::Vector3f> points,
                                                   const Eigen::Vector3d& mean, double tolerance) {
  // Centred coordinates: better conditioned, and the same for a translated copy of the points.
  std::vector<Eigen::Vector3d> centred(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) centred[i] = points[i].cast<double>() - mean;
  auto corners = detail::QuickhullCorners(centred, tolerance);
  if (!corners || corners->size() < 4) corners = detail::QhullCorners(centred, tolerance);
  if (!corners || corners->size() < 4) return std::nullopt;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const std::int32_t i : *corners) sum += points[static_cast<std::size_t>(i)].cast<double>();
  HullBarycentre h;
  h.barycentre = (sum / static_cast<double>(corners->size())).cast<float>();
  h.num_vertices = static_cast<int>(corners->size());
  h.shape = HullShape::kPolyhedron;
  return h;
}

}  // namespace

StatusOr<HullBarycentre> ConvexHullBarycentre(std::span<const Eigen::Vector3f> points) {
  if (points.empty()) return InvalidArgument("convex hull: no points");
  if (points.size() > static_cast<std::size_t>(std::numeric_limits<int>::max() / 3)) {
    return InvalidArgument("convex hull: {} points are too many", points.size());
  }
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite()) {
      return InvalidArgument("convex hull: point {} has a non-finite coordinate", i);
    }
  }

  const PrincipalFrame frame = PrincipalAxes(points);
  const double largest = frame.extent[0];
  // Below this spread an axis is flat, and facets this close to coplanar are one face: 10 um
  // per metre of object size, well above float rounding of indoor coordinates and well below
  // any real shape. Relative to the object alone, so a translated copy gives the same answer.
  const double tolerance = kRelativeTolerance * largest;
  HullBarycentre out;
  if (largest <= tolerance) {
    out.barycentre = frame.mean.cast<float>();
    out.shape = HullShape::kPoint;
    out.num_vertices = 1;
    return out;
  }
  if (frame.extent[1] <= tolerance) {
    const auto& a = points[static_cast<std::size_t>(frame.min_index0)];
    const auto& b = points[static_cast<std::size_t>(frame.max_index0)];
    out.barycentre = ((a.cast<double>() + b.cast<double>()) / 2.0).cast<float>();
    out.shape = HullShape::kSegment;
    out.num_vertices = 2;
    return out;
  }
  if (frame.extent[2] > tolerance && points.size() >= 4) {
    if (auto polyhedron = PolyhedronBarycentre(points, frame.mean, tolerance)) return *polyhedron;
  }
  return PolygonBarycentre(points, frame, tolerance);
}

}  // namespace sgalign
