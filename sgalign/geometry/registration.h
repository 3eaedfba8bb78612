// Point-cloud registration for the service (method.md section 5; paper Sec. 3.4):
//  - RegisterFromObjectMatches: SGAligner's way. For every matched object pair (source object,
//    reference object) extract point correspondences on the two objects' own points only (FPFH +
//    mutual nearest neighbours, local_features.h / feature_matching.h), pool them over all
//    matched pairs, and fit one rigid transform robustly (robust_fit.h), optionally refined by
//    point-to-plane ICP on the matched objects' points (icp.h).
//  - RegisterFullClouds: the baseline. The same matcher and robust fit, same parameters, on the
//    two whole sub-scene clouds.
//  - CheckFullCloudOverlap: the baseline's own overlap decision (the counterpart of SGAligner's
//    alignment score xi, paper Sec. 4.2 "overlap check").
//
// Results: a RegistrationResult (registration_result.h). success=false with a
// failure_reason, and the identity transform, when the evidence is too weak (no matches, too few
// correspondences or inliers, inliers on a line), never a transform nobody should trust.
// `fitness` and `rmse` follow Open3D: the fraction of the registered source points (the matched
// objects' points, or the whole source cloud) whose nearest reference point lies closer than the
// inlier threshold after the transform, and the RMS distance of those pairs. `matches_used` is
// left empty: the caller that chose the node matches owns them.
//
// `putative` / `detail`, when not null, receive the correspondences the robust fit saw (pooled
// over the matched objects, after the prior gate), e.g. for the paper's inlier ratio IR and FMR
// (sgalign/geometry/metrics/registration_metrics.h); they are overwritten.
//
// Errors (Status): an object match naming an object the scene does not have, or an invalid
// configuration, is INVALID_ARGUMENT. Thread-safety: pure functions; each call allocates its own
// scratch, so calls may run concurrently.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <span>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "sgalign/core/scene_graph.h"
#include "sgalign/core/status.h"
#include "sgalign/geometry/feature_matching.h"
#include "sgalign/geometry/icp.h"
#include "sgalign/geometry/local_features.h"
#include "sgalign/geometry/object_icp.h"
#include "sgalign/geometry/registration_result.h"
#include "sgalign/geometry/robust_fit.h"

namespace sgalign {

struct RegistrationConfig {
  FeatureConfig features;
  FeatureMatchConfig matching;
  RansacConfig ransac;  // inlier threshold 0.03 m, confidence 0.999 (method.md section 5)
  RobustEstimator estimator = RobustEstimator::kRansac;
  bool refine_icp = true;
  IcpConfig icp;
  // The evidence a transform needs; below any of these the result is success=false.
  int min_correspondences = 6;
  int min_inliers = 10;
  float min_inlier_ratio = 0.F;
  // Standard deviation (metres) of the inliers' source points along their second principal
  // axis: inliers along one line leave the rotation about it undetermined.
  float min_inlier_spread = 0.05F;
  // With a coarse prior (coarse_alignment.h), correspondences whose source point lands farther
  // than this (metres) from its reference point under the prior are dropped before the fit.
  float prior_gate = 0.5F;
  // Object matches only: a first attempt leaves out the matched pairs that involve a planar
  // object (IsPlanarObject with this thickness): FPFH is alike at every point of a plane, and
  // walls, floors and ceilings hold most points of an indoor scan, so describing them costs most
  // of the time for few useful correspondences (docs/geometry.md). Their points still serve ICP
  // and the fitness. Only when that attempt fails (success=false) are all pairs used. <= 0
  // describes every object at once.
  float planar_object_thickness = 0.015F;
};

// The standard deviation (metres) of the object's points along their smallest principal axis;
// 0 for fewer than 3 points.
float ObjectThickness(const SceneObject& object);
// True when ObjectThickness(object) < thickness: flat (fewer than 3 points count as flat);
// thickness <= 0 gives false.
bool IsPlanarObject(const SceneObject& object, float thickness);

// INVALID_ARGUMENT naming the first out-of-range field.
Status ValidateRegistrationConfig(const RegistrationConfig& config);

// (source object id, reference object id). A source object may appear several times, once per
// candidate (top-K node matching); each object's descriptors are computed once.
using ObjectMatch = std::pair<std::int32_t, std::int32_t>;

// What a registration from object matches used.
struct ObjectRegistrationDetail {
  std::vector<PointCorrespondence> putative;      // what the final robust fit saw
  std::vector<std::int32_t> described_source;     // objects whose descriptors were used, ascending
  std::vector<std::int32_t> described_reference;
  bool planar_fallback = false;  // the attempt without planar objects failed; all pairs were used
};

StatusOr<RegistrationResult> RegisterFromObjectMatches(
    const SceneGraph& source, const SceneGraph& reference, std::span<const ObjectMatch> matches,
    const RegistrationConfig& config,
    const std::optional<Eigen::Matrix4f>& coarse_prior = std::nullopt,
    std::vector<PointCorrespondence>* putative = nullptr);
StatusOr<RegistrationResult> RegisterFromObjectMatches(
    const SceneGraph& source, const SceneGraph& reference, std::span<const ObjectMatch> matches,
    const RegistrationConfig& config, const std::optional<Eigen::Matrix4f>& coarse_prior,
    ObjectRegistrationDetail* detail);

// Descriptors by object id (ComputeFpfhFeatures of each object's points with the config's
// FeatureConfig): what RegisterFromObjectMatches computes for the objects it uses. A caller that
// registers one scene many times (top-K variants, many pairs, a mosaic) computes them once and
// uses RegisterFromObjectFeatures.
using ObjectFeatures = std::map<std::int32_t, LocalFeatures>;

// RegisterFromObjectMatches with each object's descriptors from `lookup` (source = true for the
// source scene's objects), asked for an object only when the fit uses it (planar objects only
// when the fit without them fails): a per-scene cache computes them there, once. The ids are
// validated before any lookup; elapsed_ms covers the lookups too.
using DescriptorLookup = std::function<const LocalFeatures&(bool source, std::int32_t id)>;
StatusOr<RegistrationResult> RegisterFromObjectDescriptors(const SceneGraph& source,
                                                           const SceneGraph& reference,
                                                           std::span<const ObjectMatch> matches,
                                                           const DescriptorLookup& lookup,
                                                           const RegistrationConfig& config);

// RegisterFromObjectMatches with the descriptors given: every object a match names must have an
// entry (INVALID_ARGUMENT otherwise; an empty entry gives no correspondences). elapsed_ms covers
// matching, the fit and ICP, not the descriptors; detail->described_* name the entries used.
StatusOr<RegistrationResult> RegisterFromObjectFeatures(
    const SceneGraph& source, const SceneGraph& reference, std::span<const ObjectMatch> matches,
    const ObjectFeatures& source_features, const ObjectFeatures& reference_features,
    const RegistrationConfig& config,
    const std::optional<Eigen::Matrix4f>& coarse_prior = std::nullopt,
    ObjectRegistrationDetail* detail = nullptr);

// The final fit of a verified alignment (the pipeline's Register): object-level ICP
// (object_icp.h) on the matched objects' points, each voxel-downsampled by config.icp.voxel_size
// and then spread-subsampled to fit.source_samples / fit.reference_samples per object, from
// `pose` (the pose search's transform, already fitted on the objects' samples). A success
// when Open3D's fitness of the matched source points against the matched reference points at
// the inlier threshold reaches min_fitness (seed kPoseIcp, no correspondences, inliers = the
// points within the threshold); else success=false with the fitness reached. verified and
// coarse_transform (= pose) are set either way. INVALID_ARGUMENT for an unknown object id or
// zero samples.
struct PoseFitConfig {
  // Coarse to fine, 0.15 m to 0.03 m, up to 20 steps each, the finest stage's tilt up to
  // 0.1 rad: chosen on validation by the fit's accuracy (`sgalign tune`,
  // docs/tune/sgalign-inv-pose-fit.md).
  ObjectIcpConfig icp{{0.15F, 0.03F}, 20, 0.1F};
  float min_fitness = 0.2F;
  // ICP's points per object (SpreadSubsample of the downsampled points; each > 0): a wall's
  // thousands of points constrain the pose hardly better than a few hundred, and cost their
  // number in every step. The most that keep Register within its time budget: more are a little
  // more accurate on validation and cost 8-10 ms a pair (docs/geometry-notes.md, "The final
  // fit's points per object").
  std::size_t source_samples = 256;
  std::size_t reference_samples = 1024;
};
StatusOr<RegistrationResult> RegisterFromPose(const SceneGraph& source, const SceneGraph& reference,
                                              std::span<const ObjectMatch> matches,
                                              const Eigen::Matrix4f& pose,
                                              const RegistrationConfig& config,
                                              const PoseFitConfig& fit);

StatusOr<RegistrationResult> RegisterFullClouds(const PointCloud& source,
                                                const PointCloud& reference,
                                                const RegistrationConfig& config,
                                                std::vector<PointCorrespondence>* putative = nullptr);

// The robust fit, evidence checks and optional ICP shared by both entry points, over ready
// correspondences. src_points / ref_points are the clouds ICP and the fitness use.
RegistrationResult RegisterCorrespondences(std::span<const PointCorrespondence> correspondences,
                                           std::span<const Eigen::Vector3f> src_points,
                                           std::span<const Eigen::Vector3f> ref_points,
                                           const RegistrationConfig& config);

// The full-cloud baseline's overlap decision. The paper gives GeoTransformer a scene-level
// matchability (mean correspondence score, threshold 0.2); FPFH has no learned score, so the
// decision value is either the robust fit's inlier ratio (default) or the mean match score of
// the correspondences. Both are reported; `threshold` applies to the chosen one, and a failed
// registration is never "overlapping"; like xi, a pair is overlapping when its value is strictly
// above the threshold. Calibrate the threshold on the benchmark's overlapping
// and non-overlapping pairs (docs/geometry.md).
enum class OverlapValue { kInlierRatio, kMeanMatchScore };
struct FullCloudOverlapConfig {
  OverlapValue value = OverlapValue::kInlierRatio;
  float threshold = 0.05F;
};
struct FullCloudOverlap {
  RegistrationResult registration;
  float inlier_ratio = 0.F;
  float mean_match_score = 0.F;
  float value = 0.F;  // the chosen decision value
  bool overlapping = false;
};
// CheckFullCloudOverlap with both clouds' descriptors given (ComputeFpfhFeatures of source.xyz and
// reference.xyz with config.features); registration.elapsed_ms then leaves the descriptors out.
StatusOr<FullCloudOverlap> CheckFullCloudOverlapWithFeatures(
    const PointCloud& source, const PointCloud& reference, const LocalFeatures& source_features,
    const LocalFeatures& reference_features, const RegistrationConfig& config,
    const FullCloudOverlapConfig& overlap, std::vector<PointCorrespondence>* putative = nullptr);

StatusOr<FullCloudOverlap> CheckFullCloudOverlap(const PointCloud& source,
                                                 const PointCloud& reference,
                                                 const RegistrationConfig& config,
                                                 const FullCloudOverlapConfig& overlap,
                                                 std::vector<PointCorrespondence>* putative = nullptr);

}  // namespace sgalign
