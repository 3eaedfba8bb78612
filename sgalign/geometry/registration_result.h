// What a registration returns (registration.h): the transform, its evidence and where it came
// from. Its own header so that the mosaic (mosaic.h) and the API (pipeline.h) can name it
// without the registration's configuration. Values only.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "sgalign/core/node_match.h"

namespace sgalign {

// Where a node-match registration's transform came from.
enum class RegistrationSeed {
  kPointFit,              // the point-level robust fit (no verified coarse transform, or it agreed)
  kPointFitWithoutPrior,  // the point-level fit on the verified pairs without the coarse prior
                          // (the fit with it failed or disagreed with the coarse transform)
  kUnverifiedFit,  // the paper's fit on unverified top-K matches (the verified fits failed or
                   // disagreed with the coarse transform, and this one succeeded)
  kCoarseIcp,      // ICP from the verified coarse transform (it agreed best with the scenes,
                   // or nothing else succeeded)
  kFullCloud,      // the full-cloud registration, the last resort (RegisterOptions::
                   // full_cloud_fallback): the node-match estimates failed or the scenes agreed
                   // with it clearly more
};

// The seed's name in the API and the reports: "point_fit", "point_fit_without_prior",
// "unverified_fit", "coarse_icp", "full_cloud".
inline std::string_view RegistrationSeedName(RegistrationSeed seed) {
  switch (seed) {
    case RegistrationSeed::kPointFit:
      return "point_fit";
    case RegistrationSeed::kPointFitWithoutPrior:
      return "point_fit_without_prior";
    case RegistrationSeed::kUnverifiedFit:
      return "unverified_fit";
    case RegistrationSeed::kCoarseIcp:
      return "coarse_icp";
    case RegistrationSeed::kFullCloud:
      return "full_cloud";
  }
  return "point_fit";
}

struct RegistrationResult {
  bool success = false;  // false: evidence too weak; transform is identity
  std::string failure_reason;
  Eigen::Matrix4f transform = Eigen::Matrix4f::Identity();  // maps source into reference frame
  int inliers = 0;
  int correspondences = 0;
  float inlier_ratio = 0.F;
  float fitness = 0.F;
  float rmse = 0.F;
  std::vector<NodeMatch> matches_used;
  double elapsed_ms = 0.0;
  // Node matches only: whether they were verified, the coarse transform (identity when not),
  // and which estimate the transform is.
  bool verified = false;
  Eigen::Matrix4f coarse_transform = Eigen::Matrix4f::Identity();
  RegistrationSeed seed = RegistrationSeed::kPointFit;
};

}  // namespace sgalign
