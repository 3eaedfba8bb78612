#include "sgalign/geometry/object_icp.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#include "sgalign/geometry/icp.h"

namespace sgalign {
namespace {

constexpr int kNormalNeighbours = 10;

enum class Motion { kYaw, kRigid };

// The point-to-plane normal equations at transform t. Unknowns: a rotation (wx, wy, wz) about
// the moved points' mean, then a translation; kYaw leaves wx and wy out (their rows stay zero).
// Linearising about that mean rather than the frame's origin keeps rotation and translation
// apart where the scenes lie far from their origin.
struct NormalEquations {
  Eigen::Matrix<double, 6, 6> jtj = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> jtr = Eigen::Matrix<double, 6, 1>::Zero();
  std::size_t pairs = 0;
  Eigen::Vector3d pivot = Eigen::Vector3d::Zero();
};

struct PlanePair {
  Eigen::Vector3d p, q, n;  // moved source point, reference point, reference normal
};

std::vector<PlanePair> PlanePairs(const MatchedObjectSet& set, const Eigen::Matrix4f& t,
                                  float distance) {
  const float max_d2 = distance * distance;
  const Eigen::Matrix3f r = t.topLeftCorner<3, 3>();
  const Eigen::Vector3f d = t.topRightCorner<3, 1>();
  std::vector<PlanePair> pairs;
  for (std::size_t o = 0; o < set.size(); ++o) {
    const PointKdTree& tree = set.reference(o);
    for (const Eigen::Vector3f& x : set.source(o)) {
      const Eigen::Vector3f moved = r * x + d;
      const auto nn = tree.NearestWithin(moved, max_d2);
      if (!nn) continue;
      const Eigen::Vector3f& n = set.normals(o)[nn->index];
      if (n.squaredNorm() < 0.5F) continue;  // no normal: too few neighbours
      pairs.push_back(
          {moved.cast<double>(), tree.points()[nn->index].cast<double>(), n.cast<double>()});
    }
  }
  return pairs;
}

NormalEquations BuildNormalEquations(const std::vector<PlanePair>& pairs, Motion motion) {
  NormalEquations eq;
  eq.pairs = pairs.size();
  if (pairs.empty()) return eq;
  for (const PlanePair& pr : pairs) eq.pivot += pr.p;
  eq.pivot /= static_cast<double>(pairs.size());
  for (const PlanePair& pr : pairs) {
    // d/dw of the moved point: w x (p - pivot); of the residual: (p - pivot) x n.
    Eigen::Matrix<double, 6, 1> j;
    j << (pr.p - eq.pivot).cross(pr.n), pr.n;
    if (motion == Motion::kYaw) j.head<2>().setZero();
    eq.jtj += j * j.transpose();
    eq.jtr += j * (pr.p - pr.q).dot(pr.n);
  }
  return eq;
}

// Gauss-Newton steps at one correspondence distance.
Eigen::Matrix4f IcpStage(const MatchedObjectSet& set, Eigen::Matrix4f t, float distance,
                         int iterations, Motion motion) {
  const std::size_t unknowns = motion == Motion::kRigid ? 6 : 4;
  for (int it = 0; it < iterations; ++it) {
    const NormalEquations eq = BuildNormalEquations(PlanePairs(set, t, distance), motion);
    if (eq.pairs < 2 * unknowns) break;
    // The damping also keeps kYaw's zero rows solvable (their step is then exactly zero).
    const Eigen::Matrix<double, 6, 6> lhs =
        eq.jtj + 1e-6 * static_cast<double>(eq.pairs) * Eigen::Matrix<double, 6, 6>::Identity();
    const Eigen::Matrix<double, 6, 1> step = lhs.ldlt().solve(-eq.jtr);
    if (!step.allFinite()) break;
    const Eigen::Vector3d w = step.head<3>();
    const Eigen::Vector3d shift = step.tail<3>();
    const double angle = w.norm();
    const Eigen::Matrix3d turn = angle > 0.0
                                     ? Eigen::AngleAxisd(angle, w / angle).toRotationMatrix()
                                     : Eigen::Matrix3d::Identity();
    // p' = turn (p - pivot) + pivot + shift.
    Eigen::Matrix4f update = Eigen::Matrix4f::Identity();
    update.topLeftCorner<3, 3>() = turn.cast<float>();
    update.topRightCorner<3, 1>() = (eq.pivot + shift - turn * eq.pivot).cast<float>();
    t = update * t;
    if (std::max(angle, shift.cwiseAbs().maxCoeff()) < 1e-5) break;  // radians and metres
  }
  return t;
}

}  // namespace

ObjectCloud::ObjectCloud(std::vector<Eigen::Vector3f> points)
    : tree_(std::move(points)), normals_(PcaNormals(tree_, kNormalNeighbours)) {}

ObjectCloud::ObjectCloud(std::vector<Eigen::Vector3f> points,
                         std::span<const Eigen::Vector3f> surface)
    : tree_(std::move(points)) {
  if (surface.size() <= tree_.size()) {
    normals_ = PcaNormals(tree_, kNormalNeighbours);
    return;
  }
  const PointKdTree dense(std::vector<Eigen::Vector3f>(surface.begin(), surface.end()));
  normals_ = PcaNormalsAt(tree_.points(), dense, kNormalNeighbours);
}

MatchedObjectSet::MatchedObjectSet(std::vector<ObjectPointPair> pairs) {
  pairs_.reserve(pairs.size());
  for (ObjectPointPair& p : pairs) {
    pairs_.push_back({std::move(p.source),
                      std::make_shared<const ObjectCloud>(std::move(p.reference)),
                      std::max(0.F, p.weight)});
  }
}

MatchedObjectSet::MatchedObjectSet(std::vector<SharedPair> pairs) : pairs_(std::move(pairs)) {
  for (SharedPair& p : pairs_) p.weight = std::max(0.F, p.weight);
}

Eigen::Matrix4f RefineObjectIcp(const MatchedObjectSet& set, const Eigen::Matrix4f& initial,
                                const ObjectIcpConfig& config) {
  Eigen::Matrix4f t = initial;
  if (set.empty()) return t;
  for (float distance : config.distances) {
    t = IcpStage(set, t, distance, config.iterations, Motion::kYaw);
  }
  if (config.max_tilt > 0.F && !config.distances.empty()) {
    const Eigen::Matrix4f tilted =
        IcpStage(set, t, config.distances.back(), config.iterations, Motion::kRigid);
    if (GravityTilt(tilted) <= config.max_tilt) t = tilted;
  }
  return t;
}

float PointAgreement(std::span<const Eigen::Vector3f> source, const PointKdTree& tree,
                     const Eigen::Matrix4f& transform, float tau) {
  if (source.empty() || tree.empty() || !(tau > 0.F)) return 0.F;
  const Eigen::Matrix3f r = transform.topLeftCorner<3, 3>();
  const Eigen::Vector3f d = transform.topRightCorner<3, 1>();
  const float tau2 = tau * tau;
  double sum = 0.0;
  for (const Eigen::Vector3f& x : source) {
    // Points farther than tau add nothing.
    const auto nn = tree.NearestWithin(r * x + d, tau2);
    if (nn) sum += std::max(0.F, 1.F - nn->squared_distance / tau2);
  }
  return static_cast<float>(sum / static_cast<double>(source.size()));
}

float PoseScore(const MatchedObjectSet& set, const Eigen::Matrix4f& transform, float tau,
                std::vector<float>* per_pair) {
  if (per_pair != nullptr) per_pair->assign(set.size(), 0.F);
  float score = 0.F;
  for (std::size_t o = 0; o < set.size(); ++o) {
    const float agreement = PointAgreement(set.source(o), set.reference(o), transform, tau);
    if (per_pair != nullptr) (*per_pair)[o] = agreement;
    score += set.weight(o) * agreement;
  }
  return score;
}

float MaxPoseScore(const MatchedObjectSet& set) {
  float bound = 0.F;
  for (std::size_t o = 0; o < set.size(); ++o) bound += set.weight(o);
  return bound;
}

float GravityTilt(const Eigen::Matrix4f& transform) {
  return std::acos(std::clamp(transform(2, 2), -1.F, 1.F));
}

}  // namespace sgalign
