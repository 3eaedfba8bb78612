// SceneFeatures: the model's inputs for one scene graph (method.md section 2), produced by the one
// pre-processing path that training (via the feature export) and serving share.
//
// Row i of every per-object matrix belongs to object_ids[i]. Values, no shared state.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace sgalign {

using RowMatrixXf = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Which frame the model's inputs are expressed in.
enum class FeatureFrame {
  kWorld,      // the paper's: world-frame samples, c_root - c_i (variant "sgaligner")
  kInvariant,  // invariant_frame.h (variant "sgalign-inv")
};
using RowPoints = Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor>;

struct SceneFeatures {
  std::string scene_id;
  std::vector<std::int32_t> object_ids;       // kept objects, in row order
  int num_points = 512;                       // sampled points per object
  FeatureFrame frame = FeatureFrame::kWorld;  // a model runs only on features of its own frame

  // (num_objects * num_points) x 3, world frame (the frame the scene was given in): object i's
  // samples are rows [i * num_points, (i + 1) * num_points).
  RowPoints points;
  // Mean of all kept objects' points; the paper-faithful model subtracts the source scene's
  // centre from both scenes of a pair (method.md section 2, "Frame").
  Eigen::Vector3f centre = Eigen::Vector3f::Zero();
  // num_objects x 3: c_root - c_i, c = barycentre of the object's convex hull vertices.
  RowPoints structure;
  // num_objects x 3: the mean of each object's points, in the frame the scene was given in (for
  // the geometric verification of node matches; not a model input). Not the hull barycentre:
  // the hull's vertices among coplanar surface samples change when the scene is turned, which
  // moves the barycentre by centimetres (1-14 cm measured on box-shaped objects,
  // tests/preprocess/invariant_frame_test.cpp). Empty for features read from an export.
  RowPoints object_centres;
  // num_objects x 41: histogram of the predicates of the object's relationships.
  RowMatrixXf relationships;
  // num_objects x vocabulary size: attribute bag of words.
  RowMatrixXf attributes;
  // Directed edges of the structure graph as (source row, target row); no self-loops (the GAT
  // layers add them). Message passing goes from source to target.
  std::vector<std::array<std::int32_t, 2>> edges;
  // Each object's radius, for the verification's size allowance: the largest distance of its
  // samples from its centre (object_centres), taken in the scene's frame; graph-only features
  // (graph_features.h) take it from the box or points. Empty where a producer has none
  // (ObjectRadii then takes it from samples in the scene's frame).
  std::vector<float> object_radii;

  int num_objects() const { return static_cast<int>(object_ids.size()); }
};

}  // namespace sgalign
