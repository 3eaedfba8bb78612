// Validation of scene graphs that come from outside the process (files, requests).
//
// ValidateSceneGraph() never modifies its input and never aborts: it returns OK or the first
// problem found as INVALID_ARGUMENT (RESOURCE_EXHAUSTED for a size over a limit), with a message
// that names the scene, the object or relationship and what is wrong with it.
#pragma once

#include <cstddef>

#include "sgalign/core/scene_graph.h"
#include "sgalign/core/status.h"

namespace sgalign {

struct ValidationLimits {
  std::size_t max_objects = 10'000;
  std::size_t max_relationships = 1'000'000;
  std::size_t max_points_per_object = 2'000'000;
  std::size_t max_total_points = 50'000'000;  // objects plus scan cloud
  std::size_t max_label_length = 256;
  std::size_t max_attribute_words = 256;  // per object, all kinds together
  float max_abs_coordinate = 1.0e5F;      // metres; beyond this a cloud is corrupt
  // Every object needs at least one point. Off by default: a graph-only scene's objects have
  // none (a centroid or box at most).
  bool require_points = false;
  bool allow_empty = false;  // a scene with no objects
};

Status ValidateSceneGraph(const SceneGraph& graph, const ValidationLimits& limits = {});

}  // namespace sgalign
