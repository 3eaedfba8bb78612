// Point correspondences from local descriptors: mutual nearest neighbours in FPFH space (method.md
// section 5).
//
// Search: exact either way. kBruteForce computes squared descriptor distances a block of source
// rows at a time as |s|^2 + |r|^2 - 2 s.r with one matrix product (Eigen GEMM), and finds both
// directions' nearest neighbours in the same pass. kKdTree uses a 33-d kd-tree (nanoflann) per
// direction. kAuto (the default) takes the kd-tree when both sides have more than
// kKdTreeMinKeypoints keypoints: on the benchmark's sub-scenes (12k x 13k to 12k x 23k
// keypoints) the kd-tree took 0.33 to 0.55 of the brute force's time, on their objects (a few
// hundred to a few thousand keypoints each) 1.1 to 1.2 times as long (docs/geometry.md).
//
// A pair (i, j) is kept when reference keypoint j is the nearest descriptor of source keypoint i
// AND i is the nearest of j (mutual). Its score is 1 - d1 / d2 (Lowe's ratio turned into a
// confidence in [0, 1]): d1 the descriptor distance of the match, d2 that of the source point's
// second-nearest reference descriptor; 0.5 when the reference has a single keypoint.
//
// Pure function; thread-safe. Empty inputs give no correspondences.
#pragma once

#include <vector>

#include "sgalign/geometry/local_features.h"
#include "sgalign/geometry/robust_fit.h"

namespace sgalign {

enum class FeatureSearch { kAuto, kBruteForce, kKdTree };
inline constexpr std::size_t kKdTreeMinKeypoints = 6000;

struct FeatureMatchConfig {
  FeatureSearch search = FeatureSearch::kAuto;
  bool mutual = true;      // false: every source keypoint keeps its nearest reference keypoint
  float max_ratio = 1.0F;  // keep only d1 / d2 <= max_ratio (1 = no ratio test)
};

std::vector<PointCorrespondence> MatchFeatures(const LocalFeatures& source,
                                               const LocalFeatures& reference,
                                               const FeatureMatchConfig& config);

}  // namespace sgalign
