#include "sgalign/geometry/icp.h"

#include <cmath>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/SVD>

#include "sgalign/geometry/rigid_transform.h"
#include "sgalign/geometry/voxel_downsample.h"

namespace sgalign {
std::vector<Eigen::Vector3f> PcaNormals(const PointKdTree& tree, int k) {
  return PcaNormalsAt(tree.points(), tree, k);
}

std::vector<Eigen::Vector3f> PcaNormalsAt(std::span<const Eigen::Vector3f> at,
                                          const PointKdTree& surface, int k) {
  const auto& pts = surface.points();
  std::vector<Eigen::Vector3f> normals(at.size(), Eigen::Vector3f::Zero());
  std::vector<Neighbour> nn;
  for (std::size_t i = 0; i < at.size(); ++i) {
    surface.KNearest(at[i], static_cast<std::size_t>(std::max(3, k)), nn);
    if (nn.size() < 3) continue;
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& n : nn) mean += pts[n.index].cast<double>();
    mean /= static_cast<double>(nn.size());
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (const auto& n : nn) {
      const Eigen::Vector3d d = pts[n.index].cast<double>() - mean;
      cov += d * d.transpose();
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
    normals[i] = es.eigenvectors().col(0).cast<float>();  // smallest eigenvalue first
  }
  return normals;
}

IcpResult RefinePointToPlane(std::span<const Eigen::Vector3f> src,
                             std::span<const Eigen::Vector3f> ref, const Eigen::Matrix4f& initial,
                             const IcpConfig& config) {
  IcpResult result;
  result.transform = initial;
  const std::vector<Eigen::Vector3f> src_pts = VoxelDownsample(src, config.voxel_size);
  const PointKdTree ref_tree(VoxelDownsample(ref, config.voxel_size));
  if (src_pts.size() < 6 || ref_tree.size() < 6) return result;
  const std::vector<Eigen::Vector3f> normals = PcaNormals(ref_tree, config.normal_neighbours);
  const float max_d2 = config.max_correspondence_distance * config.max_correspondence_distance;

  Eigen::Matrix4d t = initial.cast<double>();
  for (int it = 0; it < config.max_iterations; ++it) {
    const Eigen::Matrix4f tf = t.cast<float>();
    Eigen::Matrix<double, 6, 6> jtj = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> jtr = Eigen::Matrix<double, 6, 1>::Zero();
    int pairs = 0;
    for (const auto& p : src_pts) {
      const Eigen::Vector3f pt = TransformPoint(tf, p);
      const auto nn = ref_tree.NearestWithin(pt, max_d2);
      if (!nn) continue;
      const Eigen::Vector3d n = normals[nn->index].cast<double>();
      if (n.squaredNorm() < 0.5) continue;
      const Eigen::Vector3d pd = pt.cast<double>();
      // Linearised residual ((I + [w]x) p + dt - q) . n = r + (p x n) . w + n . dt
      const double r = (pd - ref_tree.points()[nn->index].cast<double>()).dot(n);
      Eigen::Matrix<double, 6, 1> j;
      j << pd.cross(n), n;
      jtj += j * j.transpose();
      jtr += j * r;
      ++pairs;
    }
    result.pairs = pairs;
    if (pairs < 6) break;
    // A little damping keeps the step bounded where the geometry leaves a direction free
    // (one plane, two parallel planes).
    jtj += 1e-9 * static_cast<double>(pairs) * Eigen::Matrix<double, 6, 6>::Identity();
    const Eigen::Matrix<double, 6, 1> x = jtj.ldlt().solve(-jtr);
    if (!x.allFinite()) break;
    const Eigen::Vector3d w = x.head<3>();
    const double angle = w.norm();
    Eigen::Matrix3d dr = Eigen::Matrix3d::Identity();
    if (angle > 0.0) dr = Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
    Eigen::Matrix4d update = Eigen::Matrix4d::Identity();
    update.topLeftCorner<3, 3>() = dr;
    update.topRightCorner<3, 1>() = x.tail<3>();
    t = update * t;
    result.iterations = it + 1;
    if (angle + x.tail<3>().norm() < config.convergence_delta) {
      result.converged = true;
      break;
    }
  }
  // Re-orthonormalise the rotation accumulated in double precision.
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(t.topLeftCorner<3, 3>(),
                                              Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d r = svd.matrixU() * svd.matrixV().transpose();
  if (r.determinant() < 0) {
    Eigen::Matrix3d u = svd.matrixU();
    u.col(2) = -u.col(2);
    r = u * svd.matrixV().transpose();
  }
  t.topLeftCorner<3, 3>() = r;
  result.transform = t.cast<float>();
  return result;
}

AlignmentQuality EvaluateAlignment(std::span<const Eigen::Vector3f> src, const PointKdTree& ref,
                                   const Eigen::Matrix4f& transform, float threshold) {
  AlignmentQuality q;
  if (src.empty() || ref.empty()) return q;
  const float t2 = threshold * threshold;
  double sum = 0.0;
  for (const auto& p : src) {
    const auto nn = ref.NearestWithin(TransformPoint(transform, p), t2);
    if (nn && nn->squared_distance < t2) {
      ++q.matched;
      sum += nn->squared_distance;
    }
  }
  q.fitness = static_cast<float>(q.matched) / static_cast<float>(src.size());
  q.rmse = q.matched > 0 ? static_cast<float>(std::sqrt(sum / q.matched)) : 0.F;
  return q;
}

}  // namespace sgalign
