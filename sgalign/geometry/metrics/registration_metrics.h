// The paper's registration metrics (paper Sec. 4.2, supp. "Registration Metrics"; method.md
// section 5), one definition each. `sgalign eval` and the tests use these.
//
// Conventions: transforms map the source frame into the reference frame; `gt` is the
// ground-truth transform, `est` the estimate. Distances are in metres unless a name says cm.
// Pure functions; thread-safe. RegistrationMetricsAccumulator is not thread-safe: one per thread.
#pragma once

#include <span>
#include <vector>

#include <Eigen/Core>

#include "sgalign/geometry/point_correspondence.h"

namespace sgalign {

inline constexpr double kRegistrationRecallRmse = 0.2;    // m: RR counts RMSE < 0.2 m
inline constexpr double kInlierResidual = 0.1;            // m: IR counts residual < 0.1 m
inline constexpr double kFeatureMatchInlierRatio = 0.05;  // FMR counts IR > 0.05

// RRE: geodesic angle between the rotations, acos((trace(R_est^T R_gt) - 1) / 2), in degrees.
double RelativeRotationErrorDeg(const Eigen::Matrix4f& est, const Eigen::Matrix4f& gt);

// RTE: ||t_est - t_gt|| in centimetres.
double RelativeTranslationErrorCm(const Eigen::Matrix4f& est, const Eigen::Matrix4f& gt);

// RMSE over the ground-truth correspondences (supp. eq. for RR): with q* = T_gt p*, the error of
// the estimate at p* is ||T_est p* - T_gt p*||; `source_points` are the p* (the source scene's
// points that have a counterpart in the reference). 0 for an empty set.
double GroundTruthRmse(std::span<const Eigen::Vector3f> source_points, const Eigen::Matrix4f& est,
                       const Eigen::Matrix4f& gt);

// IR: fraction of the putative correspondences whose residual ||T_gt p - q|| under the
// ground-truth transform is below `threshold` (0.1 m). 0 for an empty set.
double InlierRatio(std::span<const PointCorrespondence> correspondences, const Eigen::Matrix4f& gt,
                   double threshold = kInlierResidual);

// The paper's modified Chamfer distance (supp. eq., after RPM-Net), squared distances:
//   CD = 1/|P| sum_{p in P} min_{q in Q_raw} ||T(p) - q||^2
//      + 1/|Q| sum_{q in Q} min_{p in P_raw} ||q - T(p)||^2
// P, Q: the source and reference clouds as registered (source frame, reference frame); P_raw,
// Q_raw: the raw / clean clouds of the same scenes in the same frames (pass P and Q again when
// there is no separate clean cloud). T = est. Infinity when any of the four sets is empty.
double ModifiedChamferDistance(std::span<const Eigen::Vector3f> p, std::span<const Eigen::Vector3f> q,
                               std::span<const Eigen::Vector3f> p_raw,
                               std::span<const Eigen::Vector3f> q_raw, const Eigen::Matrix4f& est);

// Everything the tables report for one pair.
// The overlap of a pair, as the ground-truth RMSE measures it: the source points whose nearest
// reference point (both in one frame) lies within `radius`. Independent captures of one surface
// share no point exactly, so the overlap is a neighbourhood: 10 cm, about twice the median
// distance from a shared object's point to the other sub-scene in real 3RScan pairs (3.8 cm).
inline constexpr float kOverlapPointRadius = 0.10F;
std::vector<Eigen::Vector3f> OverlapSourcePoints(std::span<const Eigen::Vector3f> source,
                                                 std::span<const Eigen::Vector3f> reference,
                                                 float radius = kOverlapPointRadius);

struct PairRegistrationMetrics {
  bool estimated = false;   // the registration returned a transform (success = true)
  double rre_deg = 0.0;
  double rte_cm = 0.0;
  double rmse = 0.0;        // GroundTruthRmse
  bool registered = false;  // estimated && rmse < 0.2 m (RR)
  double inlier_ratio = 0.0;
  bool feature_match = false;  // inlier_ratio > 0.05 (FMR)
  double chamfer = 0.0;
};

struct PairRegistrationInput {
  bool success = false;                    // RegistrationResult::success
  Eigen::Matrix4f est = Eigen::Matrix4f::Identity();
  Eigen::Matrix4f gt = Eigen::Matrix4f::Identity();
  std::span<const Eigen::Vector3f> gt_source_points;        // for the RMSE
  std::span<const PointCorrespondence> correspondences;    // for IR
  std::span<const Eigen::Vector3f> source, reference;      // for CD
  std::span<const Eigen::Vector3f> source_raw, reference_raw;  // for CD; empty = source/reference
};

// A failed registration (success = false) keeps its metrics at their defaults except IR and FMR
// (which judge the correspondences, not the transform): it is not registered, and it is left out
// of the RRE/RTE/CD means.
PairRegistrationMetrics EvaluatePairRegistration(const PairRegistrationInput& input);

// Means over pairs, as in the paper's tables. RRE, RTE and CD are averaged over the pairs with an
// estimate ("all registered point cloud pairs", supp.); the *_recalled variants over the pairs
// that pass RR only, as GeoTransformer reports them. RR and FMR are over all pairs.
struct RegistrationSummary {
  int pairs = 0;
  int estimated = 0;
  double registration_recall = 0.0;   // RR
  double feature_match_recall = 0.0;  // FMR
  double mean_inlier_ratio = 0.0;
  double mean_rre_deg = 0.0;
  double mean_rte_cm = 0.0;
  double mean_chamfer = 0.0;
  double mean_rre_deg_recalled = 0.0;
  double mean_rte_cm_recalled = 0.0;
};

class RegistrationMetricsAccumulator {
 public:
  void Add(const PairRegistrationMetrics& pair);
  void Merge(const RegistrationMetricsAccumulator& other);
  RegistrationSummary Finish() const;

 private:
  int pairs_ = 0, estimated_ = 0, registered_ = 0, feature_match_ = 0;
  double ir_ = 0.0, rre_ = 0.0, rte_ = 0.0, cd_ = 0.0, rre_rec_ = 0.0, rte_rec_ = 0.0;
};

}  // namespace sgalign
