// BuildSceneFeatures: the one pre-processing path (method.md section 2) from a scene graph to
// the model's inputs, shared by training (through the feature export, feature_export.h) and by
// serving.
//
// Steps: drop objects with fewer than min_object_points points (they and their relationships
// leave the graph); reject a scene with fewer than min_objects kept objects; per kept object, in
// the scene's object order: farthest point sampling to num_points (world frame), convex-hull
// barycentre, attribute bag of words; then the relationship histogram, root, structure feature
// c_root - c_i and structure edges over the kept objects; centre = mean of all kept objects'
// points. With FeatureFrame::kInvariant, the same samples are expressed in each object's
// canonical frame, the structure features are invariant_frame.h's and centre is zero (no hull:
// nothing of that frame uses a barycentre).
//
// Deterministic: object k's samples depend only on (seed, scene_id, object id, its points),
// not on the other objects or their order.
// Thread-safety: pure function; the vocabulary is only read.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "sgalign/core/scene_graph.h"
#include "sgalign/core/status.h"
#include "sgalign/preprocess/attribute_vocabulary.h"
#include "sgalign/preprocess/farthest_point_sampling.h"
#include "sgalign/preprocess/invariant_frame.h"
#include "sgalign/preprocess/relationship_histogram.h"
#include "sgalign/preprocess/scene_features.h"
#include "sgalign/preprocess/structure_graph.h"

namespace sgalign {

struct FeatureOptions {
  int num_points = kDefaultSampledPoints;  // FPS samples per object
  std::size_t min_object_points = 50;      // objects with fewer points are dropped
  int min_objects = 2;                     // scenes with fewer kept objects are rejected
  StructureEdges structure_edges = StructureEdges::kComplete;  // the reference's choice
  HistogramOptions histogram;                                  // outgoing, no "none" supplement
  std::uint64_t seed = 0;  // sampling seed (see ObjectSamplingSeed)
  // kWorld: the paper's inputs. kInvariant: each object's samples in its canonical frame,
  // the distance/height structure features and centre = 0 (invariant_frame.h).
  FeatureFrame frame = FeatureFrame::kWorld;
  // Objects placed by their position instead of sampled points, every object kept, one
  // "sample" each (graph_features.h): the graph-only model's input. num_points and
  // min_object_points are then unused.
  bool graph_only = false;
};

// INVALID_ARGUMENT for out-of-range options (num_points < 1 or > 65536, min_objects < 1).
Status ValidateFeatureOptions(const FeatureOptions& options);

// What pre-processing did to one scene, for logs and statistics.
struct FeatureReport {
  std::vector<std::int32_t> dropped_object_ids;  // too few points, in scene order
  std::int32_t root_object_id = 0;
  int unknown_attribute_words = 0;          // words not in the vocabulary (ignored)
  std::size_t relationships_kept = 0;       // distinct triples between kept objects
  std::size_t relationships_duplicate = 0;  // repeated triples (counted once)
  std::size_t relationships_dropped = 0;    // with a dropped end
  // Barycentres from the flat/line/point fallback; 0 in the invariant frame, which uses none.
  int degenerate_hulls = 0;
};

// The farthest-point samples of a scene's kept objects (indices into each object's points, in
// scene order), the costly part of a build that does not depend on the frame or the structure
// options: two builds of one scene that sample alike (the same num_points, seed and
// min_object_points: the pose-invariant model and the pose search's world-frame model) share
// them. Filled by a build that is given an empty or other-sampled one, reused by a build that
// is given a matching one; the features are the same either way.
struct SceneSamples {
  int num_points = 0;
  std::uint64_t seed = 0;
  std::size_t min_object_points = 0;
  std::vector<std::vector<std::int32_t>> objects;
};

// Errors (never a partial result):
// - INVALID_ARGUMENT: bad options; duplicate object ids; a relationship with an unknown predicate
//   or an id that is not an object of the scene; a non-finite point of a kept object;
// - FAILED_PRECONDITION: fewer than options.min_objects objects with enough points (the message
//   gives the counts), the spec's "drop a sub-scan with fewer than 2 objects".
StatusOr<SceneFeatures> BuildSceneFeatures(const SceneGraph& graph,
                                           const AttributeVocabulary& vocab,
                                           const FeatureOptions& options,
                                           FeatureReport* report = nullptr,
                                           SceneSamples* samples = nullptr);

// World-frame features of the scene moved by a rigid transform (rotation part orthonormal): the
// samples, centres and scene centre move, the structure rows (differences of centres) turn.
// INVALID_ARGUMENT for features of the invariant frame (they do not move).
StatusOr<SceneFeatures> TransformedWorldFeatures(const SceneFeatures& features,
                                                 const Eigen::Matrix4f& transform);

}  // namespace sgalign
