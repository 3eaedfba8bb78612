// Local 3-D descriptors for point correspondences: voxel downsampling, normals and FPFH (Rusu,
// Blodow and Beetz, ICRA 2009; 33 bins) computed with PCL. This is the project's classical
// stand-in for the learned correspondence extractor of the paper (GeoTransformer, paper Sec. 3.4
// and method.md section 5: "a classical local-feature matcher from PCL, e.g. FPFH").
//
// Normal orientation: PCL orients normals towards a viewpoint (the origin by default), which
// depends on the frame a scene is stored in and would make the descriptors of the two scenes
// disagree when one is moved. Here each normal is flipped to point away from the centroid of
// the cloud it was computed on (an object, or a whole sub-scene), a rule that moves with the
// cloud.
//
// Thread-safety: pure function; `threads` > 1 uses OpenMP inside PCL. Failure: never throws;
// an empty or too sparse cloud gives an empty LocalFeatures.
#pragma once

#include <span>
#include <vector>

#include <Eigen/Core>

namespace sgalign {

inline constexpr int kFpfhBins = 33;
using FpfhDescriptors = Eigen::Matrix<float, Eigen::Dynamic, kFpfhBins, Eigen::RowMajor>;

// Defaults are chosen for indoor objects at 3RScan-like density (benchmark.md: 21k-27k points
// per sub-scene, about 200 points per square metre, spacing about 7 cm); docs/geometry.md gives
// the sweep behind them. At that density the voxel grid mostly merges near-duplicates, and the
// normal radius must hold about 14 neighbours (0.15 m) for normals that agree between two
// independent samplings of one surface.
struct FeatureConfig {
  float voxel_size = 0.025F;     // metres; <= 0 disables downsampling
  float normal_radius = 0.15F;   // metres; PCA of the neighbours within it
  float feature_radius = 0.25F;  // metres; FPFH support
  int min_neighbours = 5;        // points with fewer neighbours within normal_radius are dropped
  int threads = 1;               // OpenMP threads for normals and FPFH (1 = PCL's serial classes)
};

// The keypoints that kept a valid descriptor: points[i] has normals[i] and descriptors.row(i).
struct LocalFeatures {
  std::vector<Eigen::Vector3f> points;
  std::vector<Eigen::Vector3f> normals;
  FpfhDescriptors descriptors;

  std::size_t size() const { return points.size(); }
  bool empty() const { return points.empty(); }
};

LocalFeatures ComputeFpfhFeatures(std::span<const Eigen::Vector3f> points,
                                  const FeatureConfig& config);

}  // namespace sgalign
