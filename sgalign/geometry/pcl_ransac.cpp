// PCL's RANSAC over the same correspondences (robust_fit.h), kept for comparison with
// FitRigidRansac. PCL stays in this translation unit.
#include <numeric>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/ransac.h>
#include <pcl/sample_consensus/sac_model_registration.h>

#include "sgalign/geometry/robust_fit.h"

namespace sgalign {

RigidFit FitRigidPclRansac(std::span<const PointCorrespondence> c, const RansacConfig& config) {
  RigidFit fit;
  if (c.size() < 3) {
    fit.failure_reason = "fewer than 3 correspondences (" + std::to_string(c.size()) + ")";
    return fit;
  }
  pcl::PointCloud<pcl::PointXYZ>::Ptr src(new pcl::PointCloud<pcl::PointXYZ>);
  pcl::PointCloud<pcl::PointXYZ>::Ptr ref(new pcl::PointCloud<pcl::PointXYZ>);
  src->reserve(c.size());
  ref->reserve(c.size());
  for (const auto& x : c) {
    src->push_back(pcl::PointXYZ(x.source.x(), x.source.y(), x.source.z()));
    ref->push_back(pcl::PointXYZ(x.reference.x(), x.reference.y(), x.reference.z()));
  }
  pcl::Indices indices(c.size());
  std::iota(indices.begin(), indices.end(), 0);
  // random=false: PCL seeds its sampler with a fixed value, so results are repeatable.
  auto model = std::make_shared<pcl::SampleConsensusModelRegistration<pcl::PointXYZ>>(
      src, indices, /*random=*/false);
  model->setInputTarget(ref, indices);
  pcl::RandomSampleConsensus<pcl::PointXYZ> sac(model, static_cast<double>(config.inlier_threshold));
  sac.setProbability(config.confidence);
  sac.setMaxIterations(config.max_iterations);
  if (!sac.computeModel()) {
    fit.failure_reason = "PCL RANSAC found no model among " + std::to_string(c.size()) +
                         " correspondences";
    return fit;
  }
  fit.iterations = -1;  // PCL does not report its sample count
  fit.hypotheses = -1;
  pcl::Indices inliers;
  sac.getInliers(inliers);
  Eigen::VectorXf coeffs;
  sac.getModelCoefficients(coeffs);
  Eigen::VectorXf refined = coeffs;
  if (inliers.size() >= 3) model->optimizeModelCoefficients(inliers, coeffs, refined);
  Eigen::Matrix4f t;
  for (int row = 0; row < 4; ++row) t.row(row) = refined.segment<4>(row * 4);
  fit.success = true;
  fit.transform = t;
  fit.inliers = CorrespondenceInliers(c, t, config.inlier_threshold);
  return fit;
}

}  // namespace sgalign
