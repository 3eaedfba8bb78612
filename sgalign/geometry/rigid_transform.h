// Rigid transforms as 4x4 matrices (a point p maps to R p + t) and the closed-form least-squares
// fits every robust estimator of this module builds on.
//
// Pure functions of their arguments; thread-safe.
#pragma once

#include <optional>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "sgalign/core/scene_graph.h"

namespace sgalign {

Eigen::Matrix4f MakeRigidTransform(const Eigen::Matrix3f& rotation, const Eigen::Vector3f& translation);
// Rotation by `yaw_rad` about the gravity axis z, then translation.
Eigen::Matrix4f YawTranslationTransform(float yaw_rad, const Eigen::Vector3f& translation);
// The inverse of a rigid transform (R^T, -R^T t), exact for rotation matrices.
Eigen::Matrix4f InverseRigidTransform(const Eigen::Matrix4f& transform);

inline Eigen::Vector3f TransformPoint(const Eigen::Matrix4f& transform, const Eigen::Vector3f& p) {
  return transform.topLeftCorner<3, 3>() * p + transform.topRightCorner<3, 1>();
}
std::vector<Eigen::Vector3f> TransformPoints(const Eigen::Matrix4f& transform,
                                             std::span<const Eigen::Vector3f> points);
// Transforms xyz; colour is kept.
PointCloud TransformCloud(const Eigen::Matrix4f& transform, const PointCloud& cloud);

// Geodesic angle of a rotation matrix in degrees: acos((trace(R) - 1) / 2), evaluated as
// atan2(sin, cos) for accuracy near 0.
double RotationAngleDeg(const Eigen::Matrix3d& rotation);

// Least-squares rigid transform T minimising sum ||T src_i - ref_i||^2 (Umeyama 1991 without
// scale, via Eigen::umeyama in double precision). nullopt when the sizes differ, fewer than 3
// pairs are given, or the source points are (nearly) collinear, where the rotation about the
// line is not determined.
std::optional<Eigen::Matrix4f> FitRigidTransform(std::span<const Eigen::Vector3f> src,
                                                 std::span<const Eigen::Vector3f> ref);

// Least-squares 4-DoF transform (yaw about z + translation) minimising sum ||T src_i - ref_i||^2:
// yaw = atan2(sum cross_z, sum dot) of the centred horizontal coordinates, translation from the
// centroids. nullopt when the sizes differ, no pair is given, or the horizontal spread is zero
// with more than one point (one pair gives a pure translation with yaw 0).
std::optional<Eigen::Matrix4f> FitYawTranslation(std::span<const Eigen::Vector3f> src,
                                                 std::span<const Eigen::Vector3f> ref);

// The mean of the points (zero for an empty set).
Eigen::Vector3f Centroid(std::span<const Eigen::Vector3f> points);

}  // namespace sgalign
