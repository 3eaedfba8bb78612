#include "sgalign/geometry/metrics/reconstruction_metrics.h"

#include <cmath>
#include <vector>

#include "sgalign/core/point_kdtree.h"

namespace sgalign {
namespace {

struct Directed {
  double mean_distance = 0.0;
  double fraction_within = 0.0;
};

Directed NearestStats(std::span<const Eigen::Vector3f> from, const PointKdTree& to, float threshold) {
  double sum = 0.0;
  std::size_t within = 0;
  for (const auto& p : from) {
    const double d = std::sqrt(static_cast<double>(to.Nearest(p)->squared_distance));
    sum += d;
    if (d < threshold) ++within;
  }
  const auto n = static_cast<double>(from.size());
  return {sum / n, static_cast<double>(within) / n};
}

}  // namespace

StatusOr<ReconstructionMetrics> EvaluateReconstruction(std::span<const Eigen::Vector3f> predicted,
                                                       std::span<const Eigen::Vector3f> ground_truth,
                                                       float threshold) {
  if (predicted.empty()) return InvalidArgument("reconstruction metrics: predicted cloud is empty");
  if (ground_truth.empty()) return InvalidArgument("reconstruction metrics: ground-truth cloud is empty");
  if (!(threshold > 0.F) || !std::isfinite(threshold))
    return InvalidArgument("reconstruction metrics: threshold must be > 0 (got {})", threshold);
  const PointKdTree gt_tree(std::vector<Eigen::Vector3f>(ground_truth.begin(), ground_truth.end()));
  const PointKdTree pred_tree(std::vector<Eigen::Vector3f>(predicted.begin(), predicted.end()));
  const Directed acc = NearestStats(predicted, gt_tree, threshold);
  const Directed comp = NearestStats(ground_truth, pred_tree, threshold);
  ReconstructionMetrics m;
  m.accuracy = acc.mean_distance;
  m.completeness = comp.mean_distance;
  m.precision = acc.fraction_within;
  m.recall = comp.fraction_within;
  m.f1 = m.precision + m.recall > 0.0 ? 2.0 * m.precision * m.recall / (m.precision + m.recall) : 0.0;
  return m;
}

}  // namespace sgalign
