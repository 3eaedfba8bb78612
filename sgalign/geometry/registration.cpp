#include "sgalign/geometry/registration.h"

#include <chrono>
#include <cmath>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>

#include <Eigen/Eigenvalues>

#include "sgalign/core/point_kdtree.h"
#include "sgalign/geometry/object_icp.h"
#include "sgalign/geometry/rigid_transform.h"
#include "sgalign/geometry/voxel_downsample.h"

namespace sgalign {
namespace {

double MillisecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
      .count();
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

float ObjectThickness(const SceneObject& object) {
  const auto& pts = object.points.xyz;
  if (pts.size() < 3) return 0.F;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : pts) mean += p.cast<double>();
  mean /= static_cast<double>(pts.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : pts) {
    const Eigen::Vector3d d = p.cast<double>() - mean;
    cov += d * d.transpose();
  }
  cov /= static_cast<double>(pts.size());
  const double smallest = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(cov).eigenvalues()(0);
  return static_cast<float>(std::sqrt(std::max(0.0, smallest)));
}

bool IsPlanarObject(const SceneObject& object, float thickness) {
  return thickness > 0.F && ObjectThickness(object) < thickness;
}

Status ValidateRegistrationConfig(const RegistrationConfig& c) {
  const auto positive = [](float v) { return std::isfinite(v) && v > 0.F; };
  if (!positive(c.ransac.inlier_threshold))
    return InvalidArgument("registration: inlier_threshold must be > 0 (got {})",
                           c.ransac.inlier_threshold);
  if (!(c.ransac.confidence > 0.0 && c.ransac.confidence < 1.0))
    return InvalidArgument("registration: confidence must be in (0, 1) (got {})",
                           c.ransac.confidence);
  if (c.ransac.max_iterations < 1)
    return InvalidArgument("registration: max_iterations must be >= 1 (got {})",
                           c.ransac.max_iterations);
  if (!std::isfinite(c.features.voxel_size))
    return InvalidArgument("registration: voxel_size must be finite");
  if (!positive(c.features.normal_radius))
    return InvalidArgument("registration: normal_radius must be > 0 (got {})",
                           c.features.normal_radius);
  if (!positive(c.features.feature_radius))
    return InvalidArgument("registration: feature_radius must be > 0 (got {})",
                           c.features.feature_radius);
  if (c.features.threads < 1)
    return InvalidArgument("registration: threads must be >= 1 (got {})", c.features.threads);
  if (!(c.matching.max_ratio > 0.F))
    return InvalidArgument("registration: max_ratio must be > 0 (got {})", c.matching.max_ratio);
  if (c.refine_icp && !positive(c.icp.max_correspondence_distance))
    return InvalidArgument("registration: ICP max_correspondence_distance must be > 0");
  if (!std::isfinite(c.planar_object_thickness))
    return InvalidArgument("registration: planar_object_thickness must be finite");
  if (!positive(c.prior_gate))
    return InvalidArgument("registration: prior_gate must be > 0 (got {})", c.prior_gate);
  return Status::Ok();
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

namespace {

// Descriptors of object `id` of the source (true) or reference (false) scene.
using DescriptorSource = DescriptorLookup;

// The body shared by both entry points; ids and configuration are valid.
RegistrationResult RegisterObjects(const SceneGraph& source, const SceneGraph& reference,
                                   std::span<const ObjectMatch> matches,
                                   const DescriptorSource& descriptors,
                                   const RegistrationConfig& config,
                                   const std::optional<Eigen::Matrix4f>& coarse_prior,
                                   ObjectRegistrationDetail* detail) {
  // The matched objects' points (ICP and the fitness use them), each object once.
  std::set<std::int32_t> src_ids;
  std::set<std::int32_t> ref_ids;
  std::set<ObjectMatch> unique;
  for (const auto& m : matches) {
    src_ids.insert(m.first);
    ref_ids.insert(m.second);
    unique.insert(m);  // a repeated pair adds nothing new
  }
  std::vector<Eigen::Vector3f> src_points;
  std::vector<Eigen::Vector3f> ref_points;
  std::set<std::int32_t> planar_src;
  std::set<std::int32_t> planar_ref;
  for (std::int32_t id : src_ids) {
    const SceneObject& o = *source.FindObject(id);
    src_points.insert(src_points.end(), o.points.xyz.begin(), o.points.xyz.end());
    if (IsPlanarObject(o, config.planar_object_thickness)) planar_src.insert(id);
  }
  for (std::int32_t id : ref_ids) {
    const SceneObject& o = *reference.FindObject(id);
    ref_points.insert(ref_points.end(), o.points.xyz.begin(), o.points.xyz.end());
    if (IsPlanarObject(o, config.planar_object_thickness)) planar_ref.insert(id);
  }

  std::set<std::int32_t> described_src;
  std::set<std::int32_t> described_ref;
  std::vector<PointCorrespondence> pooled;
  // Correspondences per matched pair, pooled; with_planar = false leaves out planar objects.
  const auto attempt = [&](bool with_planar) {
    pooled.clear();
    for (const auto& [sid, rid] : unique) {
      if (!with_planar && (planar_src.count(sid) || planar_ref.count(rid))) continue;
      described_src.insert(sid);
      described_ref.insert(rid);
      const auto c =
          MatchFeatures(descriptors(true, sid), descriptors(false, rid), config.matching);
      pooled.insert(pooled.end(), c.begin(), c.end());
    }
    if (coarse_prior) {
      const float gate2 = config.prior_gate * config.prior_gate;
      std::erase_if(pooled, [&](const PointCorrespondence& c) {
        return (TransformPoint(*coarse_prior, c.source) - c.reference).squaredNorm() > gate2;
      });
    }
    return RegisterCorrespondences(pooled, src_points, ref_points, config);
  };
  const bool any_planar = !planar_src.empty() || !planar_ref.empty();
  RegistrationResult r = attempt(!any_planar);
  const bool fallback = any_planar && !r.success;
  if (fallback) r = attempt(true);
  if (detail != nullptr) {
    detail->putative = std::move(pooled);
    detail->described_source.assign(described_src.begin(), described_src.end());
    detail->described_reference.assign(described_ref.begin(), described_ref.end());
    detail->planar_fallback = fallback;
  }
  return r;
}

// Every id of the matches exists in its scene (INVALID_ARGUMENT naming the first that does not).
Status CheckObjectIds(const SceneGraph& source, const SceneGraph& reference,
                      std::span<const ObjectMatch> matches) {
  for (const auto& [sid, rid] : matches) {
    if (source.FindObject(sid) == nullptr)
      return InvalidArgument("object match ({}, {}): source scene '{}' has no object {}", sid, rid,
                             source.scene_id, sid);
    if (reference.FindObject(rid) == nullptr)
      return InvalidArgument("object match ({}, {}): reference scene '{}' has no object {}", sid,
                             rid, reference.scene_id, rid);
  }
  return Status::Ok();
}

Status CheckObjectInputs(const SceneGraph& source, const SceneGraph& reference,
                         std::span<const ObjectMatch> matches, const RegistrationConfig& config,
                         const std::optional<Eigen::Matrix4f>& coarse_prior) {
  SGALIGN_RETURN_IF_ERROR(ValidateRegistrationConfig(config));
  if (coarse_prior && !coarse_prior->allFinite())
    return InvalidArgument("registration: coarse prior transform is not finite");
  return CheckObjectIds(source, reference, matches);
}

}  // namespace

StatusOr<RegistrationResult> RegisterFromObjectMatches(
    const SceneGraph& source, const SceneGraph& reference, std::span<const ObjectMatch> matches,
    const RegistrationConfig& config, const std::optional<Eigen::Matrix4f>& coarse_prior,
    std::vector<PointCorrespondence>* putative) {
  ObjectRegistrationDetail detail;
  SGALIGN_ASSIGN_OR_RETURN(
      RegistrationResult r,
      RegisterFromObjectMatches(source, reference, matches, config, coarse_prior, &detail));
  if (putative != nullptr) *putative = std::move(detail.putative);
  return r;
}

StatusOr<RegistrationResult> RegisterFromObjectMatches(
    const SceneGraph& source, const SceneGraph& reference, std::span<const ObjectMatch> matches,
    const RegistrationConfig& config, const std::optional<Eigen::Matrix4f>& coarse_prior,
    ObjectRegistrationDetail* detail) {
  const auto start = std::chrono::steady_clock::now();
  // Validate every id before any work, so a bad request fails without partial results.
  SGALIGN_RETURN_IF_ERROR(CheckObjectInputs(source, reference, matches, config, coarse_prior));
  if (detail != nullptr) *detail = {};
  if (matches.empty()) {
    RegistrationResult r = Failure("no object matches", 0);
    r.elapsed_ms = MillisecondsSince(start);
    return r;
  }
  // Descriptors once per object, when first needed.
  ObjectFeatures src_features;
  ObjectFeatures ref_features;
  const DescriptorSource descriptors = [&](bool src, std::int32_t id) -> const LocalFeatures& {
    ObjectFeatures& cache = src ? src_features : ref_features;
    auto it = cache.find(id);
    if (it == cache.end()) {
      const SceneObject& o = *(src ? source : reference).FindObject(id);
      it = cache.emplace(id, ComputeFpfhFeatures(o.points.xyz, config.features)).first;
    }
    return it->second;
  };
  RegistrationResult r =
      RegisterObjects(source, reference, matches, descriptors, config, coarse_prior, detail);
  r.elapsed_ms = MillisecondsSince(start);
  return r;
}

StatusOr<RegistrationResult> RegisterFromObjectDescriptors(const SceneGraph& source,
                                                           const SceneGraph& reference,
                                                           std::span<const ObjectMatch> matches,
                                                           const DescriptorLookup& lookup,
                                                           const RegistrationConfig& config) {
  const auto start = std::chrono::steady_clock::now();
  SGALIGN_RETURN_IF_ERROR(CheckObjectInputs(source, reference, matches, config, std::nullopt));
  if (matches.empty()) {
    RegistrationResult r = Failure("no object matches", 0);
    r.elapsed_ms = MillisecondsSince(start);
    return r;
  }
  RegistrationResult r =
      RegisterObjects(source, reference, matches, lookup, config, std::nullopt, nullptr);
  r.elapsed_ms = MillisecondsSince(start);
  return r;
}

StatusOr<RegistrationResult> RegisterFromObjectFeatures(
    const SceneGraph& source, const SceneGraph& reference, std::span<const ObjectMatch> matches,
    const ObjectFeatures& source_features, const ObjectFeatures& reference_features,
    const RegistrationConfig& config, const std::optional<Eigen::Matrix4f>& coarse_prior,
    ObjectRegistrationDetail* detail) {
  const auto start = std::chrono::steady_clock::now();
  SGALIGN_RETURN_IF_ERROR(CheckObjectInputs(source, reference, matches, config, coarse_prior));
  for (const auto& [sid, rid] : matches) {
    if (!source_features.count(sid))
      return InvalidArgument("registration: no descriptors for source object {}", sid);
    if (!reference_features.count(rid))
      return InvalidArgument("registration: no descriptors for reference object {}", rid);
  }
  if (detail != nullptr) *detail = {};
  if (matches.empty()) {
    RegistrationResult r = Failure("no object matches", 0);
    r.elapsed_ms = MillisecondsSince(start);
    return r;
  }
  const DescriptorSource descriptors = [&](bool src, std::int32_t id) -> const LocalFeatures& {
    return (src ? source_features : reference_features).at(id);
  };
  RegistrationResult r =
      RegisterObjects(source, reference, matches, descriptors, config, coarse_prior, detail);
  r.elapsed_ms = MillisecondsSince(start);
  return r;
}

namespace {

// The pose fit's clouds. Each object's points downsampled once (the fitness uses them all); ICP
// runs on an even spread of at most fit.source_samples of a source object's and on a cloud of at
// most fit.reference_samples of a reference object's, each cloud built once.
struct PoseFitClouds {
  MatchedObjectSet set;
  // Every matched object's downsampled points, each object once (the fitness's clouds).
  std::vector<Eigen::Vector3f> source_points;
  std::vector<Eigen::Vector3f> reference_points;
};

PoseFitClouds BuildPoseFitClouds(const SceneGraph& source, const SceneGraph& reference,
                                 std::span<const ObjectMatch> matches, float voxel_size,
                                 const PoseFitConfig& fit) {
  std::map<std::int32_t, std::vector<Eigen::Vector3f>> src_points;
  std::map<std::int32_t, std::vector<Eigen::Vector3f>> ref_points;
  std::map<std::int32_t, std::shared_ptr<const ObjectCloud>> ref_clouds;
  const auto downsampled = [&](const SceneGraph& g, std::int32_t id,
                               auto& cache) -> const std::vector<Eigen::Vector3f>& {
    auto it = cache.find(id);
    if (it == cache.end()) {
      it = cache.emplace(id, VoxelDownsample(g.FindObject(id)->points.xyz, voxel_size)).first;
    }
    return it->second;
  };
  std::vector<MatchedObjectSet::SharedPair> pairs;
  for (const auto& [s, r] : matches) {
    auto cloud = ref_clouds.find(r);
    if (cloud == ref_clouds.end()) {
      const std::vector<Eigen::Vector3f>& dense = downsampled(reference, r, ref_points);
      cloud = ref_clouds
                  .emplace(r, std::make_shared<const ObjectCloud>(
                                  SpreadSubsample(dense, fit.reference_samples), dense))
                  .first;
    }
    pairs.push_back(
        {SpreadSubsample(downsampled(source, s, src_points), fit.source_samples), cloud->second});
  }
  PoseFitClouds out{MatchedObjectSet(std::move(pairs)), {}, {}};
  for (const auto& [id, xyz] : src_points) {
    out.source_points.insert(out.source_points.end(), xyz.begin(), xyz.end());
  }
  for (const auto& [id, xyz] : ref_points) {
    out.reference_points.insert(out.reference_points.end(), xyz.begin(), xyz.end());
  }
  return out;
}

}  // namespace

StatusOr<RegistrationResult> RegisterFromPose(const SceneGraph& source, const SceneGraph& reference,
                                              std::span<const ObjectMatch> matches,
                                              const Eigen::Matrix4f& pose,
                                              const RegistrationConfig& config,
                                              const PoseFitConfig& fit) {
  SGALIGN_RETURN_IF_ERROR(CheckObjectInputs(source, reference, matches, config, pose));
  if (fit.source_samples == 0 || fit.reference_samples == 0) {
    return InvalidArgument(
        "pose fit: source_samples and reference_samples must be > 0 (got {}, {})",
        fit.source_samples, fit.reference_samples);
  }
  const auto start = std::chrono::steady_clock::now();
  PoseFitClouds clouds = BuildPoseFitClouds(source, reference, matches, config.icp.voxel_size, fit);
  const Eigen::Matrix4f t = RefineObjectIcp(clouds.set, pose, fit.icp);
  // Open3D's fitness on the matched objects: their source points against all their reference
  // points, each object once.
  const PointKdTree ref_tree(std::move(clouds.reference_points));
  const AlignmentQuality q =
      EvaluateAlignment(clouds.source_points, ref_tree, t, config.ransac.inlier_threshold);
  RegistrationResult r;
  r.verified = true;
  r.coarse_transform = pose;
  r.seed = RegistrationSeed::kPoseIcp;
  r.fitness = q.fitness;
  r.rmse = q.rmse;
  r.inliers = q.matched;
  if (matches.empty() || q.fitness < fit.min_fitness) {
    r.failure_reason = fmt::format("ICP from the pose reached fitness {:.3f} < {:.3f} on {} pairs",
                                   q.fitness, fit.min_fitness, matches.size());
  } else {
    r.success = true;
    r.transform = t;
  }
  r.elapsed_ms = MillisecondsSince(start);
  return r;
}

StatusOr<RegistrationResult> RegisterFullClouds(const PointCloud& source,
                                                const PointCloud& reference,
                                                const RegistrationConfig& config,
                                                std::vector<PointCorrespondence>* putative) {
  SGALIGN_ASSIGN_OR_RETURN(FullCloudOverlap check,
                           CheckFullCloudOverlap(source, reference, config, {}, putative));
  return check.registration;
}

StatusOr<FullCloudOverlap> CheckFullCloudOverlap(const PointCloud& source,
                                                 const PointCloud& reference,
                                                 const RegistrationConfig& config,
                                                 const FullCloudOverlapConfig& overlap,
                                                 std::vector<PointCorrespondence>* putative) {
  const auto start = std::chrono::steady_clock::now();
  SGALIGN_RETURN_IF_ERROR(ValidateRegistrationConfig(config));
  const LocalFeatures src_features = ComputeFpfhFeatures(source.xyz, config.features);
  const LocalFeatures ref_features = ComputeFpfhFeatures(reference.xyz, config.features);
  SGALIGN_ASSIGN_OR_RETURN(FullCloudOverlap out, CheckFullCloudOverlapWithFeatures(
                                                     source, reference, src_features, ref_features,
                                                     config, overlap, putative));
  out.registration.elapsed_ms = MillisecondsSince(start);
  return out;
}

StatusOr<FullCloudOverlap> CheckFullCloudOverlapWithFeatures(
    const PointCloud& source, const PointCloud& reference, const LocalFeatures& source_features,
    const LocalFeatures& reference_features, const RegistrationConfig& config,
    const FullCloudOverlapConfig& overlap, std::vector<PointCorrespondence>* putative) {
  const auto start = std::chrono::steady_clock::now();
  SGALIGN_RETURN_IF_ERROR(ValidateRegistrationConfig(config));
  if (!std::isfinite(overlap.threshold))
    return InvalidArgument("overlap check: threshold must be finite");
  const auto correspondences = MatchFeatures(source_features, reference_features, config.matching);
  FullCloudOverlap out;
  out.registration = RegisterCorrespondences(correspondences, source.xyz, reference.xyz, config);
  out.registration.elapsed_ms = MillisecondsSince(start);
  double score_sum = 0.0;
  for (const auto& c : correspondences) score_sum += c.score;
  out.mean_match_score =
      correspondences.empty() ? 0.F : static_cast<float>(score_sum / correspondences.size());
  out.inlier_ratio = out.registration.success ? out.registration.inlier_ratio : 0.F;
  out.value = overlap.value == OverlapValue::kInlierRatio ? out.inlier_ratio : out.mean_match_score;
  out.overlapping = out.registration.success && out.value > overlap.threshold;
  if (putative != nullptr) *putative = correspondences;
  return out;
}

}  // namespace sgalign
