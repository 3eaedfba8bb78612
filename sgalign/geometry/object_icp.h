// Object-level ICP and the score that judges a pose by matched objects.
//
// Both work on a set of matched object pairs (a source object's points and its counterpart's in
// the reference scene). Each source point is paired with the nearest point of ITS counterpart
// only, never with the nearest point of the whole reference scene: a rectangular room's shell
// turned by 180 degrees lies on itself, but each wall then lies on the opposite one, and a chair
// moved onto the next chair lies on a chair, not on its own counterpart.
//
//  - RefineObjectIcp: point-to-plane ICP (Chen and Medioni 1992) through a coarse-to-fine list
//    of correspondence distances, Gauss-Newton steps linearised about the moved points' mean.
//    The coarse stages move about gravity only (yaw + translation, 4 DoF: scans agree on "up" to
//    a degree or two); the finest stage may also take out a tilt of gravity up to `max_tilt`.
//    Point-to-plane lets the part of a wall one scan sees slide along the part the other sees,
//    where point-to-point would pull the two parts onto each other.
//  - PoseScore: an MSAC-style score (Torr and Zisserman 2000, truncated quadratic loss): per pair,
//    its weight times the mean over the source object's points of max(0, 1 - d^2 / tau^2), d the
//    distance of the moved point to its counterpart's nearest point. Every object weighs the
//    same whatever its number of points, so walls and floors do not outvote the furniture, and a
//    wrong pair costs its own weight only.
//
// Pure functions over an immutable MatchedObjectSet; thread-safe.
#pragma once

#include <memory>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "sgalign/core/point_kdtree.h"

namespace sgalign {

// One matched pair's points: the source object's (queried) and the reference object's (searched).
struct ObjectPointPair {
  std::vector<Eigen::Vector3f> source;
  std::vector<Eigen::Vector3f> reference;
  float weight = 1.F;  // the pair's weight in PoseScore (>= 0)
};

// A reference object's points with their kd-tree and PCA normals: built once, shared by every
// set that pairs the object (a search tries many poses of the same objects).
class ObjectCloud {
 public:
  explicit ObjectCloud(std::vector<Eigen::Vector3f> points);
  // `points` drawn from `surface`: their normals from their neighbours in `surface`, so that a
  // sparse subsample keeps the normals of the dense cloud (10 neighbours of a sparse L-shaped
  // object would span both its faces).
  ObjectCloud(std::vector<Eigen::Vector3f> points, std::span<const Eigen::Vector3f> surface);
  const PointKdTree& tree() const { return tree_; }
  std::span<const Eigen::Vector3f> normals() const { return normals_; }

 private:
  PointKdTree tree_;
  std::vector<Eigen::Vector3f> normals_;
};

// The matched pairs: each source object's points and its counterpart's cloud.
class MatchedObjectSet {
 public:
  explicit MatchedObjectSet(std::vector<ObjectPointPair> pairs);  // builds every cloud
  struct SharedPair {
    std::vector<Eigen::Vector3f> source;
    std::shared_ptr<const ObjectCloud> reference;
    float weight = 1.F;
  };
  explicit MatchedObjectSet(std::vector<SharedPair> pairs);

  std::size_t size() const { return pairs_.size(); }
  bool empty() const { return pairs_.empty(); }
  std::span<const Eigen::Vector3f> source(std::size_t o) const { return pairs_[o].source; }
  const PointKdTree& reference(std::size_t o) const { return pairs_[o].reference->tree(); }
  std::span<const Eigen::Vector3f> normals(std::size_t o) const {
    return pairs_[o].reference->normals();
  }
  float weight(std::size_t o) const { return pairs_[o].weight; }

 private:
  std::vector<SharedPair> pairs_;
};

struct ObjectIcpConfig {
  std::vector<float> distances = {0.4F, 0.15F, 0.06F};  // metres, coarse to fine, each > 0
  int iterations = 10;                                  // Gauss-Newton steps per distance
  // The finest stage may also tilt gravity by up to this (radians); a larger tilt is refused
  // and that stage's result about gravity kept. 0 = about gravity only.
  float max_tilt = 0.1F;
};

// `initial` (source -> reference) refined; `initial` itself when the set gives too few pairs.
Eigen::Matrix4f RefineObjectIcp(const MatchedObjectSet& set, const Eigen::Matrix4f& initial,
                                const ObjectIcpConfig& config);

// The score of `transform` (see above); per pair in `per_pair` when not null (the unweighted
// mean, 0..1).
float PoseScore(const MatchedObjectSet& set, const Eigen::Matrix4f& transform, float tau,
                std::vector<float>* per_pair = nullptr);

// The largest score any transform can reach: the pairs' weights summed in PoseScore's order (each
// agreement is at most 1, and rounding keeps the order), so PoseScore(set, t, tau) <= this.
float MaxPoseScore(const MatchedObjectSet& set);
// The mean of max(0, 1 - d^2 / tau^2) over the source points, d to the nearest point of `tree`:
// one pair's term of PoseScore, for pairs outside a set (e.g. every candidate of a ranking).
float PointAgreement(std::span<const Eigen::Vector3f> source, const PointKdTree& tree,
                     const Eigen::Matrix4f& transform, float tau);

// The angle between gravity (z) moved by the transform's rotation and gravity, radians.
float GravityTilt(const Eigen::Matrix4f& transform);

}  // namespace sgalign
