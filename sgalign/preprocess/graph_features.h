// The graph-only pre-processing (FeatureOptions::graph_only): a scene's model inputs from its
// graph and where its objects are, without sampling points. The input of the graph-only model
// (variant "sgalign-graph": structure, relationships and attributes; no object encoder), for
// scenes whose objects have no points (annotations without clouds, Hydra-style graphs) and for
// scenes with points reduced to the same quantities, so that training and serving see one input.
//
// Per object, in the scene's order, every object kept (no point minimum):
//   position  ObjectPosition: the mean of its points, else its centroid, else its box's centre;
//   bottom    its lowest point, else its box's lowest corner, else its position's height;
//   radius    the largest distance of its points from their mean, else half its box's diagonal,
//             else 0 (the verification's size allowance, match_verification.h).
// Then as BuildSceneFeatures: attribute bag, relationship histogram, structure edges, and the
// structure rows of the options' frame (world: c_root - c_i on the positions; invariant: the
// distance/height features with the floor at the lowest bottom). The one "sample" of each object
// is its position (num_points = 1), so that the feature export and its readers are unchanged.
//
// When some object has no position at all (a graph without geometry), the structure rows are
// zero and object_centres is empty: such a scene can be matched on relationships and attributes
// only, and nothing geometric can be verified.
//
// Thread-safety: pure function.
#pragma once

#include "sgalign/core/scene_graph.h"
#include "sgalign/core/status.h"
#include "sgalign/preprocess/scene_features_builder.h"

namespace sgalign {

// The errors of BuildSceneFeatures, FAILED_PRECONDITION when the scene has fewer than
// options.min_objects objects.
StatusOr<SceneFeatures> BuildGraphFeatures(const SceneGraph& graph,
                                           const AttributeVocabulary& vocab,
                                           const FeatureOptions& options,
                                           FeatureReport* report = nullptr);

}  // namespace sgalign
