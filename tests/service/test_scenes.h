// Small valid scene graphs for the service tests: `objects` objects with labels from a fixed
// list, a few points each, offset by `shift` metres, and a chain of relationships.
#pragma once

#include <string>

#include "sgalign/core/scene_graph.h"

namespace sgalign::service::testing {

SceneGraph MakeScene(const std::string& scene_id, int objects = 4,
                     Eigen::Vector3f shift = Eigen::Vector3f::Zero(), int points_per_object = 8);

}  // namespace sgalign::service::testing
