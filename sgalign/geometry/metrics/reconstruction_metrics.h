// The paper's 3-D reconstruction metrics for mosaicking (paper Table 6; supp. table
// "3D Reconstruction Metric Definitions"), at the distance threshold 0.05 m:
//   Acc       = mean over predicted points p of min_{p* in GT} ||p - p*||
//   Comp      = mean over ground-truth points p* of min_{p in predicted} ||p - p*||
//   Precision = fraction of predicted points with that distance < threshold
//   Recall    = fraction of ground-truth points with that distance < threshold
//   F1        = 2 P R / (P + R) (0 when P + R = 0)
// The supplementary's caption names p the ground truth and p* the prediction, which would swap
// Acc with Comp and Precision with Recall; these are the definitions of the work it cites
// (NeuralRecon, Sun et al. 2021), where accuracy is measured from the prediction.
//
// For a mosaic: predicted = the merged cloud (mosaic.h) and ground truth = the full scan cloud,
// both in the same frame (move the merged cloud by the origin sub-scene's ground-truth pose into
// the scan frame first). Nearest neighbours use a kd-tree (nanoflann).
//
// Errors: an empty cloud or a non-positive threshold is INVALID_ARGUMENT. Pure; thread-safe.
#pragma once

#include <span>

#include <Eigen/Core>

#include "sgalign/core/status.h"

namespace sgalign {

inline constexpr float kReconstructionThreshold = 0.05F;  // metres

struct ReconstructionMetrics {
  double accuracy = 0.0;      // m, lower is better
  double completeness = 0.0;  // m, lower is better
  double precision = 0.0;
  double recall = 0.0;
  double f1 = 0.0;
};

StatusOr<ReconstructionMetrics> EvaluateReconstruction(std::span<const Eigen::Vector3f> predicted,
                                                       std::span<const Eigen::Vector3f> ground_truth,
                                                       float threshold = kReconstructionThreshold);

}  // namespace sgalign
