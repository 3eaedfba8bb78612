// Coarse registration straight from the scene graph, and geometric verification of node matches
// (method.md section 6): a robust rigid fit on the CENTRES of candidate object matches, then every
// candidate is re-scored by its consistency with the best hypothesis.
//
// Model: 4-DoF by default (yaw about the gravity axis z + translation), as the benchmark moves
// sub-scenes by a rotation about gravity plus a translation (benchmark.md); 2-match minimal
// samples. 6-DoF (any rotation) is optional, with 3-match samples. When the number of minimal
// samples is at most `max_exhaustive_samples` every one is tried (deterministic and optimal);
// otherwise samples are drawn at random (seeded) until the confidence is reached.
//
// A hypothesis is scored by its consensus: the number of distinct source objects with at least
// one candidate whose centre lands within `inlier_threshold` of its reference centre; ties go to
// the larger sum of re-scored candidate scores. The winner is refitted by least squares on one
// consistent candidate per source (the closest), until the set is stable.
//
// Centre threshold: centres of the same object seen in two partial sub-scenes differ because each
// sees a different part of it (a sofa cut in half moves its centroid by up to half its length);
// 0.3 m keeps most such pairs while two different objects of a room rarely land that close
// (docs/geometry.md).
//
// Errors: an index outside the centre vectors or a non-finite centre is INVALID_ARGUMENT.
// Weak evidence (fewer than `min_consistent` consistent sources) is success=false with a reason.
// Pure function; thread-safe.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "sgalign/core/scene_graph.h"
#include "sgalign/core/status.h"

namespace sgalign {

// A candidate node match: indices into the source / reference centre vectors, and the node
// matcher's similarity (any non-negative confidence).
struct CandidateMatch {
  int src_index = 0;
  int ref_index = 0;
  float score = 1.F;
};

enum class CoarseModel { kYawTranslation, kRigid };

struct VerificationConfig {
  CoarseModel model = CoarseModel::kYawTranslation;
  float inlier_threshold = 0.3F;  // metres, on ||T c_src - c_ref||
  int min_consistent = 3;         // distinct consistent source objects needed for success
  // Two matches closer than this (horizontally for 4-DoF) fix the rotation poorly.
  float min_sample_separation = 0.3F;
  std::int64_t max_exhaustive_samples = 50'000;
  double confidence = 0.999;
  int max_iterations = 20'000;  // random samples, when not exhaustive
  int refinement_rounds = 5;
  std::uint64_t seed = 7;
};

struct CoarseAlignment {
  bool success = false;
  std::string failure_reason;
  // Maps source into reference; identity when success is false (residuals, consistency and
  // score then describe the best hypothesis, for diagnosis only).
  Eigen::Matrix4f transform = Eigen::Matrix4f::Identity();
  std::vector<int> consistent;   // indices into candidates within the threshold, ascending
  std::vector<float> residuals;  // per candidate: ||T c_src - c_ref|| (metres)
  // Per candidate: score * max(0, 1 - (residual / threshold)^2), a Tukey-like weight; 0 for
  // inconsistent candidates.
  std::vector<float> rescored;
  int consistent_sources = 0;  // distinct source objects among `consistent`
  float score = 0.F;           // sum over consistent sources of their best re-scored candidate
};

StatusOr<CoarseAlignment> VerifyMatchesGeometrically(
    std::span<const Eigen::Vector3f> src_centres, std::span<const Eigen::Vector3f> ref_centres,
    std::span<const CandidateMatch> candidates, const VerificationConfig& config);

// The centroid of each object's points, in scene order (zero for an object without points).
// Callers with hull barycentres (method.md section 2) pass those to the verification instead.
std::vector<Eigen::Vector3f> ObjectCentroids(const SceneGraph& scene);

}  // namespace sgalign
