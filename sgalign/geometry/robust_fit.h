// Robust rigid fit over pooled 3-D point correspondences: the "RANSAC family" step of the
// registration (paper Sec. 3.4, "robustly estimating the rigid point cloud transformation using
// the correspondences from all matched nodes"; method.md section 5: inlier threshold 0.03 m,
// confidence 0.999).
//
// Two estimators with one contract, so they can be compared on the same input:
//  - FitRigidRansac: this module's RANSAC on Eigen::umeyama. 3-point minimal samples, a
//    pre-rejection that is exact for inlier samples (two inliers' distances agree within
//    2 * threshold, by the triangle inequality), MSAC scoring (truncated squared residuals),
//    a least-squares refit of every new best model on its inliers (LO-RANSAC style), early
//    termination from the confidence, and a final least-squares refit on the inliers iterated
//    until the inlier set is stable. Deterministic for a given seed.
//  - FitRigidPclRansac: PCL's RandomSampleConsensus with SampleConsensusModelRegistration,
//    followed by PCL's least-squares refit on its inliers (deterministic: PCL's fixed seed).
//
// Both return success=false with a reason (fewer than 3 correspondences, no non-degenerate
// sample) instead of a transform; deciding whether the evidence is strong enough to trust the
// transform is the caller's job (registration.h). Pure functions; thread-safe.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "sgalign/geometry/point_correspondence.h"

namespace sgalign {

enum class RobustEstimator {
  kRansac,     // FitRigidRansac (the default; docs/geometry.md has the comparison)
  kPclRansac,  // FitRigidPclRansac
};

struct RansacConfig {
  float inlier_threshold = 0.03F;  // metres, on ||T p - q|| (method.md section 5)
  double confidence = 0.999;       // probability of drawing one all-inlier sample
  int max_iterations = 1'000'000;  // minimal samples drawn, at most
  int refinement_rounds = 10;      // final least-squares refits, at most
  std::uint64_t seed = 20230925;   // FitRigidRansac only
};

struct RigidFit {
  bool success = false;
  std::string failure_reason;
  Eigen::Matrix4f transform = Eigen::Matrix4f::Identity();  // maps source into reference
  std::vector<std::uint32_t> inliers;  // indices of inlier correspondences, ascending
  int iterations = 0;                  // minimal samples drawn (-1: not reported, PCL)
  int hypotheses = 0;                  // models fitted and scored (-1: not reported, PCL)
};

RigidFit FitRigidRansac(std::span<const PointCorrespondence> correspondences,
                        const RansacConfig& config);
RigidFit FitRigidPclRansac(std::span<const PointCorrespondence> correspondences,
                           const RansacConfig& config);
RigidFit FitRigidRobust(std::span<const PointCorrespondence> correspondences,
                        const RansacConfig& config, RobustEstimator estimator);

// Indices (ascending) of the correspondences with ||T source - reference|| < threshold.
std::vector<std::uint32_t> CorrespondenceInliers(std::span<const PointCorrespondence> correspondences,
                                                 const Eigen::Matrix4f& transform, float threshold);

// Least-squares rigid refit on the given correspondences (FitRigidTransform); nullopt when they
// are fewer than 3 or degenerate.
std::optional<Eigen::Matrix4f> RefitOnCorrespondences(
    std::span<const PointCorrespondence> correspondences, std::span<const std::uint32_t> subset);

}  // namespace sgalign
