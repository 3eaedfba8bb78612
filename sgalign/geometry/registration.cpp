#include "sgalign/geometry/registration.h"

#include <chrono>
#include <cmath>
#include <map>
#include <set>
#include <string>

#include <Eigen/Eigenvalues>

#include "sgalign/geometry/point_kdtree.h"
#include "sgalign/geometry/rigid_transform.h"

namespace sgalign {
namespace {

double MillisecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

RegistrationResult Failure(std::string reason, int correspondences) {
  RegistrationResult r;
  r.success = false;
  r.failure_reason = std::move(reason);
  r.correspondences = correspondences;
  return r;
}

// Standard deviation along the second principal axis of the inliers' source points.
double SecondaryStdDev(std::span<const PointCorrespondence> c, std::span<const std::uint32_t> idx) {
  if (idx.size() < 2) return 0.0;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (auto i : idx) mean += c[i].source.cast<double>();
  mean /= static_cast<double>(idx.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (auto i : idx) {
    const Eigen::Vector3d d = c[i].source.cast<double>() - mean;
    cov += d * d.transpose();
  }
  cov /= static_cast<double>(idx.size());
  const Eigen::Vector3d ev = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(cov).eigenvalues();
  return std::sqrt(std::max(0.0, ev(1)));
}

}  // namespace

Status ValidateRegistrationConfig(const RegistrationConfig& c) {
  const auto positive = [](float v) { return std::isfinite(v) && v > 0.F; };
  if (!positive(c.ransac.inlier_threshold))
    return InvalidArgument("registration: inlier_threshold must be > 0 (got {})", c.ransac.inlier_threshold);
  if (!(c.ransac.confidence > 0.0 && c.ransac.confidence < 1.0))
    return InvalidArgument("registration: confidence must be in (0, 1) (got {})", c.ransac.confidence);
  if (c.ransac.max_iterations < 1)
    return InvalidArgument("registration: max_iterations must be >= 1 (got {})", c.ransac.max_iterations);
  if (!std::isfinite(c.features.voxel_size))
    return InvalidArgument("registration: voxel_size must be finite");
  if (!positive(c.features.normal_radius))
    return InvalidArgument("registration: normal_radius must be > 0 (got {})", c.features.normal_radius);
  if (!positive(c.features.feature_radius))
    return InvalidArgument("registration: feature_radius must be > 0 (got {})", c.features.feature_radius);
  if (c.features.threads < 1)
    return InvalidArgument("registration: threads must be >= 1 (got {})", c.features.threads);
  if (!(c.matching.max_ratio > 0.F))
    return InvalidArgument("registration: max_ratio must be > 0 (got {})", c.matching.max_ratio);
  if (c.refine_icp && !positive(c.icp.max_correspondence_distance))
    return InvalidArgument("registration: ICP max_correspondence_distance must be > 0");
  if (!positive(c.prior_gate))
    return InvalidArgument("registration: prior_gate must be > 0 (got {})", c.prior_gate);
  return Status::Ok();
}

RegistrationConfig RegistrationConfigFromOptions(const RegisterOptions& options) {
  RegistrationConfig c;
  c.ransac.inlier_threshold = options.inlier_threshold;
  c.ransac.confidence = options.confidence;
  c.refine_icp = options.refine_icp;
  return c;
}

RegistrationResult RegisterCorrespondences(std::span<const PointCorrespondence> correspondences,
                                           std::span<const Eigen::Vector3f> src_points,
                                           std::span<const Eigen::Vector3f> ref_points,
                                           const RegistrationConfig& config) {
  const int n = static_cast<int>(correspondences.size());
  if (n < config.min_correspondences) {
    return Failure("too few point correspondences (" + std::to_string(n) + " < " +
                       std::to_string(config.min_correspondences) + ")",
                   n);
  }
  const RigidFit fit = FitRigidRobust(correspondences, config.ransac, config.estimator);
  if (!fit.success) return Failure("robust fit failed: " + fit.failure_reason, n);
  const int inliers = static_cast<int>(fit.inliers.size());
  const float ratio = static_cast<float>(inliers) / static_cast<float>(n);
  if (inliers < config.min_inliers) {
    return Failure("too few inliers (" + std::to_string(inliers) + " of " + std::to_string(n) +
                       " correspondences, need " + std::to_string(config.min_inliers) + ")",
                   n);
  }
  if (ratio < config.min_inlier_ratio) {
    return Failure("inlier ratio " + std::to_string(ratio) + " below " +
                       std::to_string(config.min_inlier_ratio),
                   n);
  }
  if (SecondaryStdDev(correspondences, fit.inliers) < config.min_inlier_spread) {
    return Failure("inliers are (nearly) collinear: rotation about their line is undetermined", n);
  }

  const float tau = config.ransac.inlier_threshold;
  const PointKdTree ref_tree(std::vector<Eigen::Vector3f>(ref_points.begin(), ref_points.end()));
  Eigen::Matrix4f transform = fit.transform;
  AlignmentQuality quality = EvaluateAlignment(src_points, ref_tree, transform, tau);
  if (config.refine_icp) {
    const IcpResult icp = RefinePointToPlane(src_points, ref_points, transform, config.icp);
    const AlignmentQuality refined = EvaluateAlignment(src_points, ref_tree, icp.transform, tau);
    // ICP polishes; it must not make the overlap worse (e.g. slide along a wall).
    if (refined.fitness >= quality.fitness) {
      transform = icp.transform;
      quality = refined;
    }
  }
  RegistrationResult r;
  r.success = true;
  r.transform = transform;
  r.correspondences = n;
  r.inliers = static_cast<int>(CorrespondenceInliers(correspondences, transform, tau).size());
  r.inlier_ratio = static_cast<float>(r.inliers) / static_cast<float>(n);
  r.fitness = quality.fitness;
  r.rmse = quality.rmse;
  return r;
}

StatusOr<RegistrationResult> RegisterFromObjectMatches(
    const SceneGraph& source, const SceneGraph& reference, std::span<const ObjectMatch> matches,
    const RegistrationConfig& config, const std::optional<Eigen::Matrix4f>& coarse_prior) {
  const auto start = std::chrono::steady_clock::now();
  SGALIGN_RETURN_IF_ERROR(ValidateRegistrationConfig(config));
  if (coarse_prior && !coarse_prior->allFinite())
    return InvalidArgument("registration: coarse prior transform is not finite");

  // Validate every id before any work, so a bad request fails without partial results.
  std::map<std::int32_t, const SceneObject*> src_objects;
  std::map<std::int32_t, const SceneObject*> ref_objects;
  for (const auto& [sid, rid] : matches) {
    const SceneObject* s = source.FindObject(sid);
    if (s == nullptr)
      return InvalidArgument("object match ({}, {}): source scene '{}' has no object {}", sid, rid,
                             source.scene_id, sid);
    const SceneObject* r = reference.FindObject(rid);
    if (r == nullptr)
      return InvalidArgument("object match ({}, {}): reference scene '{}' has no object {}", sid,
                             rid, reference.scene_id, rid);
    src_objects.emplace(sid, s);
    ref_objects.emplace(rid, r);
  }
  if (matches.empty()) {
    RegistrationResult r = Failure("no object matches", 0);
    r.elapsed_ms = MillisecondsSince(start);
    return r;
  }

  // Descriptors once per object, then correspondences per matched pair, pooled.
  std::map<std::int32_t, LocalFeatures> src_features;
  std::map<std::int32_t, LocalFeatures> ref_features;
  std::vector<Eigen::Vector3f> src_points;
  std::vector<Eigen::Vector3f> ref_points;
  for (const auto& [id, obj] : src_objects) {
    src_features.emplace(id, ComputeFpfhFeatures(obj->points.xyz, config.features));
    src_points.insert(src_points.end(), obj->points.xyz.begin(), obj->points.xyz.end());
  }
  for (const auto& [id, obj] : ref_objects) {
    ref_features.emplace(id, ComputeFpfhFeatures(obj->points.xyz, config.features));
    ref_points.insert(ref_points.end(), obj->points.xyz.begin(), obj->points.xyz.end());
  }
  std::vector<PointCorrespondence> pooled;
  std::set<ObjectMatch> seen;
  for (const auto& m : matches) {
    if (!seen.insert(m).second) continue;  // a repeated pair adds nothing new
    const auto pair_corr =
        MatchFeatures(src_features.at(m.first), ref_features.at(m.second), config.matching);
    pooled.insert(pooled.end(), pair_corr.begin(), pair_corr.end());
  }
  if (coarse_prior) {
    const float gate2 = config.prior_gate * config.prior_gate;
    std::erase_if(pooled, [&](const PointCorrespondence& c) {
      return (TransformPoint(*coarse_prior, c.source) - c.reference).squaredNorm() > gate2;
    });
  }
  RegistrationResult r = RegisterCorrespondences(pooled, src_points, ref_points, config);
  r.elapsed_ms = MillisecondsSince(start);
  return r;
}

StatusOr<RegistrationResult> RegisterFullClouds(const PointCloud& source,
                                                const PointCloud& reference,
                                                const RegistrationConfig& config) {
  SGALIGN_ASSIGN_OR_RETURN(FullCloudOverlap check,
                           CheckFullCloudOverlap(source, reference, config, {}));
  return check.registration;
}

StatusOr<FullCloudOverlap> CheckFullCloudOverlap(const PointCloud& source,
                                                 const PointCloud& reference,
                                                 const RegistrationConfig& config,
                                                 const FullCloudOverlapConfig& overlap) {
  const auto start = std::chrono::steady_clock::now();
  SGALIGN_RETURN_IF_ERROR(ValidateRegistrationConfig(config));
  if (!std::isfinite(overlap.threshold))
    return InvalidArgument("overlap check: threshold must be finite");
  const LocalFeatures src_features = ComputeFpfhFeatures(source.xyz, config.features);
  const LocalFeatures ref_features = ComputeFpfhFeatures(reference.xyz, config.features);
  const auto correspondences = MatchFeatures(src_features, ref_features, config.matching);
  FullCloudOverlap out;
  out.registration = RegisterCorrespondences(correspondences, source.xyz, reference.xyz, config);
  out.registration.elapsed_ms = MillisecondsSince(start);
  double score_sum = 0.0;
  for (const auto& c : correspondences) score_sum += c.score;
  out.mean_match_score =
      correspondences.empty() ? 0.F : static_cast<float>(score_sum / correspondences.size());
  out.inlier_ratio = out.registration.success ? out.registration.inlier_ratio : 0.F;
  out.value = overlap.value == OverlapValue::kInlierRatio ? out.inlier_ratio : out.mean_match_score;
  out.overlapping = out.registration.success && out.value >= overlap.threshold;
  return out;
}

}  // namespace sgalign
