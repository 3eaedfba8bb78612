#include "sgalign/geometry/metrics/registration_metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "sgalign/core/point_kdtree.h"
#include "sgalign/geometry/rigid_transform.h"

namespace sgalign {
namespace {

// Mean over `from` of the squared distance to the nearest point of `to`.
double MeanSquaredNearest(std::span<const Eigen::Vector3f> from, const PointKdTree& to) {
  double sum = 0.0;
  for (const auto& p : from) sum += to.Nearest(p)->squared_distance;
  return sum / static_cast<double>(from.size());
}

}  // namespace

double RelativeRotationErrorDeg(const Eigen::Matrix4f& est, const Eigen::Matrix4f& gt) {
  const Eigen::Matrix3d re = est.topLeftCorner<3, 3>().cast<double>();
  const Eigen::Matrix3d rg = gt.topLeftCorner<3, 3>().cast<double>();
  return RotationAngleDeg(re.transpose() * rg);
}

double RelativeTranslationErrorCm(const Eigen::Matrix4f& est, const Eigen::Matrix4f& gt) {
  return 100.0 * (est.topRightCorner<3, 1>().cast<double>() - gt.topRightCorner<3, 1>().cast<double>()).norm();
}

double GroundTruthRmse(std::span<const Eigen::Vector3f> source_points, const Eigen::Matrix4f& est,
                       const Eigen::Matrix4f& gt) {
  if (source_points.empty()) return 0.0;
  const Eigen::Matrix4d e = est.cast<double>();
  const Eigen::Matrix4d g = gt.cast<double>();
  double sum = 0.0;
  for (const auto& p : source_points) {
    const Eigen::Vector4d h(p.x(), p.y(), p.z(), 1.0);
    sum += ((e - g) * h).head<3>().squaredNorm();
  }
  return std::sqrt(sum / static_cast<double>(source_points.size()));
}

double InlierRatio(std::span<const PointCorrespondence> correspondences, const Eigen::Matrix4f& gt,
                   double threshold) {
  if (correspondences.empty()) return 0.0;
  std::size_t inliers = 0;
  for (const auto& c : correspondences)
    if ((TransformPoint(gt, c.source) - c.reference).cast<double>().norm() < threshold) ++inliers;
  return static_cast<double>(inliers) / static_cast<double>(correspondences.size());
}

double ModifiedChamferDistance(std::span<const Eigen::Vector3f> p, std::span<const Eigen::Vector3f> q,
                               std::span<const Eigen::Vector3f> p_raw,
                               std::span<const Eigen::Vector3f> q_raw, const Eigen::Matrix4f& est) {
  if (p.empty() || q.empty() || p_raw.empty() || q_raw.empty())
    return std::numeric_limits<double>::infinity();
  const PointKdTree q_raw_tree(std::vector<Eigen::Vector3f>(q_raw.begin(), q_raw.end()));
  const PointKdTree p_raw_moved(TransformPoints(est, p_raw));
  return MeanSquaredNearest(TransformPoints(est, p), q_raw_tree) + MeanSquaredNearest(q, p_raw_moved);
}

PairRegistrationMetrics EvaluatePairRegistration(const PairRegistrationInput& in) {
  PairRegistrationMetrics m;
  m.inlier_ratio = InlierRatio(in.correspondences, in.gt);
  m.feature_match = m.inlier_ratio > kFeatureMatchInlierRatio;
  if (!in.success) return m;
  m.estimated = true;
  m.rre_deg = RelativeRotationErrorDeg(in.est, in.gt);
  m.rte_cm = RelativeTranslationErrorCm(in.est, in.gt);
  m.rmse = GroundTruthRmse(in.gt_source_points, in.est, in.gt);
  m.registered = m.rmse < kRegistrationRecallRmse;
  const auto src_raw = in.source_raw.empty() ? in.source : in.source_raw;
  const auto ref_raw = in.reference_raw.empty() ? in.reference : in.reference_raw;
  m.chamfer = ModifiedChamferDistance(in.source, in.reference, src_raw, ref_raw, in.est);
  return m;
}

void RegistrationMetricsAccumulator::Add(const PairRegistrationMetrics& m) {
  ++pairs_;
  ir_ += m.inlier_ratio;
  if (m.feature_match) ++feature_match_;
  if (!m.estimated) return;
  ++estimated_;
  rre_ += m.rre_deg;
  rte_ += m.rte_cm;
  cd_ += m.chamfer;
  if (m.registered) {
    ++registered_;
    rre_rec_ += m.rre_deg;
    rte_rec_ += m.rte_cm;
  }
}

void RegistrationMetricsAccumulator::Merge(const RegistrationMetricsAccumulator& o) {
  pairs_ += o.pairs_;
  estimated_ += o.estimated_;
  registered_ += o.registered_;
  feature_match_ += o.feature_match_;
  ir_ += o.ir_;
  rre_ += o.rre_;
  rte_ += o.rte_;
  cd_ += o.cd_;
  rre_rec_ += o.rre_rec_;
  rte_rec_ += o.rte_rec_;
}

RegistrationSummary RegistrationMetricsAccumulator::Finish() const {
  RegistrationSummary s;
  s.pairs = pairs_;
  s.estimated = estimated_;
  if (pairs_ > 0) {
    s.registration_recall = static_cast<double>(registered_) / pairs_;
    s.feature_match_recall = static_cast<double>(feature_match_) / pairs_;
    s.mean_inlier_ratio = ir_ / pairs_;
  }
  if (estimated_ > 0) {
    s.mean_rre_deg = rre_ / estimated_;
    s.mean_rte_cm = rte_ / estimated_;
    s.mean_chamfer = cd_ / estimated_;
  }
  if (registered_ > 0) {
    s.mean_rre_deg_recalled = rre_rec_ / registered_;
    s.mean_rte_cm_recalled = rte_rec_ / registered_;
  }
  return s;
}

std::vector<Eigen::Vector3f> OverlapSourcePoints(std::span<const Eigen::Vector3f> source,
                                                 std::span<const Eigen::Vector3f> reference,
                                                 float radius) {
  std::vector<Eigen::Vector3f> shared;
  if (reference.empty()) return shared;
  const PointKdTree tree(std::vector<Eigen::Vector3f>(reference.begin(), reference.end()));
  const float r2 = radius * radius;
  for (const Eigen::Vector3f& p : source) {
    const auto n = tree.Nearest(p);
    if (n && n->squared_distance <= r2) shared.push_back(p);
  }
  return shared;
}

}  // namespace sgalign
