#include "sgalign/geometry/rigid_transform.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

namespace sgalign {

Eigen::Matrix4f MakeRigidTransform(const Eigen::Matrix3f& rotation,
                                   const Eigen::Vector3f& translation) {
  Eigen::Matrix4f t = Eigen::Matrix4f::Identity();
  t.topLeftCorner<3, 3>() = rotation;
  t.topRightCorner<3, 1>() = translation;
  return t;
}

Eigen::Matrix4f YawTranslationTransform(float yaw_rad, const Eigen::Vector3f& translation) {
  return MakeRigidTransform(Eigen::AngleAxisf(yaw_rad, Eigen::Vector3f::UnitZ()).toRotationMatrix(),
                            translation);
}

Eigen::Matrix4f InverseRigidTransform(const Eigen::Matrix4f& transform) {
  const Eigen::Matrix3f rt = transform.topLeftCorner<3, 3>().transpose();
  return MakeRigidTransform(rt, -rt * transform.topRightCorner<3, 1>());
}

std::vector<Eigen::Vector3f> TransformPoints(const Eigen::Matrix4f& transform,
                                             std::span<const Eigen::Vector3f> points) {
  std::vector<Eigen::Vector3f> out;
  out.reserve(points.size());
  for (const auto& p : points) out.push_back(TransformPoint(transform, p));
  return out;
}

PointCloud TransformCloud(const Eigen::Matrix4f& transform, const PointCloud& cloud) {
  PointCloud out;
  out.xyz = TransformPoints(transform, cloud.xyz);
  out.rgb = cloud.rgb;
  return out;
}

double RotationAngleDeg(const Eigen::Matrix3d& rotation) {
  // acos((trace - 1) / 2) loses half the digits near 0 (acos(1 - e) ~ sqrt(2 e)): with float
  // matrices that is a floor of about 0.02 degrees. atan2 of the sine (half the norm of the
  // skew part) and the cosine gives the same angle, accurately over [0, pi].
  const Eigen::Matrix3d& r = rotation;
  const double c = (r.trace() - 1.0) / 2.0;
  const Eigen::Vector3d axis(r(2, 1) - r(1, 2), r(0, 2) - r(2, 0), r(1, 0) - r(0, 1));
  return std::atan2(axis.norm() / 2.0, c) * 180.0 / std::numbers::pi;
}

Eigen::Vector3f Centroid(std::span<const Eigen::Vector3f> points) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const auto& p : points) sum += p.cast<double>();
  if (points.empty()) return Eigen::Vector3f::Zero();
  return (sum / static_cast<double>(points.size())).cast<float>();
}

std::optional<Eigen::Matrix4f> FitRigidTransform(std::span<const Eigen::Vector3f> src,
                                                 std::span<const Eigen::Vector3f> ref) {
  if (src.size() != ref.size() || src.size() < 3) return std::nullopt;
  const auto n = static_cast<Eigen::Index>(src.size());
  Eigen::Matrix3Xd a(3, n);
  Eigen::Matrix3Xd b(3, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    a.col(i) = src[static_cast<std::size_t>(i)].cast<double>();
    b.col(i) = ref[static_cast<std::size_t>(i)].cast<double>();
  }
  // Collinear (or coincident) source points leave the rotation about their line free: the
  // second principal variance of the source must not vanish relative to the first.
  const Eigen::Vector3d mean = a.rowwise().mean();
  const Eigen::Matrix3Xd centred = a.colwise() - mean;
  const Eigen::Matrix3d cov = centred * centred.transpose() / static_cast<double>(n);
  const Eigen::Vector3d ev = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(cov).eigenvalues();
  if (!(ev(1) > 1e-10 && ev(1) > 1e-8 * ev(2))) return std::nullopt;
  const Eigen::Matrix4d t = Eigen::umeyama(a, b, /*with_scaling=*/false);
  if (!t.allFinite()) return std::nullopt;
  return t.cast<float>();
}

std::optional<Eigen::Matrix4f> FitYawTranslation(std::span<const Eigen::Vector3f> src,
                                                 std::span<const Eigen::Vector3f> ref) {
  if (src.size() != ref.size() || src.empty()) return std::nullopt;
  const Eigen::Vector3d cs = Centroid(src).cast<double>();
  const Eigen::Vector3d cr = Centroid(ref).cast<double>();
  double sum_dot = 0.0;
  double sum_cross = 0.0;
  for (std::size_t i = 0; i < src.size(); ++i) {
    const Eigen::Vector3d p = src[i].cast<double>() - cs;
    const Eigen::Vector3d q = ref[i].cast<double>() - cr;
    sum_dot += p.x() * q.x() + p.y() * q.y();
    sum_cross += p.x() * q.y() - p.y() * q.x();
  }
  // The yaw is atan2(sum_cross, sum_dot); its cosine and sine are the sums over their norm (no
  // trigonometry: this runs for every minimal sample of the verification).
  double c = 1.0;
  double sn = 0.0;
  if (src.size() > 1) {
    if (std::abs(sum_dot) + std::abs(sum_cross) < 1e-12) return std::nullopt;
    const double norm = std::sqrt(sum_dot * sum_dot + sum_cross * sum_cross);
    c = sum_dot / norm;
    sn = sum_cross / norm;
  }
  Eigen::Matrix3d r;
  r << c, -sn, 0.0, sn, c, 0.0, 0.0, 0.0, 1.0;
  const Eigen::Vector3d t = cr - r * cs;
  return MakeRigidTransform(r.cast<float>(), t.cast<float>());
}

}  // namespace sgalign
