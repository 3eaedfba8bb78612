// A putative 3-D point correspondence between a source and a reference scene: the currency
// between the feature matcher (feature_matching.h), the robust fit (robust_fit.h) and the
// inlier-ratio metric (metrics/registration_metrics.h).
#pragma once

#include <Eigen/Core>

namespace sgalign {

// `source` is in the source frame, `reference` in the reference frame. `score` is the matcher's
// confidence in [0, 1] (1 - nearest / second-nearest descriptor distance).
struct PointCorrespondence {
  Eigen::Vector3f source = Eigen::Vector3f::Zero();
  Eigen::Vector3f reference = Eigen::Vector3f::Zero();
  float score = 1.F;
};

}  // namespace sgalign
