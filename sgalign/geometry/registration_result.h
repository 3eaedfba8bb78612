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

// Where a node-match registration's transform came from, in the order they are tried.
enum class RegistrationSeed {
  kPoseIcp,        // object-level ICP from the pose search's transform (a verified alignment)
  kUnverifiedFit,  // the paper's fit on descriptors of the top-K matches (ICP was rejected or
                   // the pair did not verify)
  kFullCloud,      // the whole clouds (RegisterOptions::full_cloud_fallback)
  kObjectCentres,  // graph-only scenes: the verified fit of the matched object centres (no
                   // points to refine it on)
};

// The seed's name in the API and the reports: "pose_icp", "unverified_fit", "full_cloud",
// "object_centres".
inline std::string_view RegistrationSeedName(RegistrationSeed seed) {
  switch (seed) {
    case RegistrationSeed::kPoseIcp:
      return "pose_icp";
    case RegistrationSeed::kUnverifiedFit:
      return "unverified_fit";
    case RegistrationSeed::kFullCloud:
      return "full_cloud";
    case RegistrationSeed::kObjectCentres:
      return "object_centres";
  }
  return "pose_icp";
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
  RegistrationSeed seed = RegistrationSeed::kPoseIcp;
};

// The registration's evidence in objects: the source objects of matches_used whose counterpart
// agrees with the verified pose (a consistent candidate); 0 for an unverified fit.
inline int ConsistentPairs(const RegistrationResult& r) {
  int n = 0;
  for (const NodeMatch& m : r.matches_used) {
    for (const MatchCandidate& c : m.candidates) {
      if (c.consistent) {
        ++n;
        break;
      }
    }
  }
  return n;
}

}  // namespace sgalign
