// Internal to the io module: the project scene-graph format read from an already parsed JSON
// document, so that LoadAnyInput parses a file once. Same contract as ParseSceneGraphJson.
#pragma once

#include <vector>

#include <nlohmann/json.hpp>

#include "sgalign/core/scene_graph.h"
#include "sgalign/core/status.h"
#include "sgalign/core/validation.h"

namespace sgalign {

StatusOr<std::vector<SceneGraph>> SceneGraphsFromJsonDocument(const nlohmann::json& doc,
                                                              const ValidationLimits& limits);

}  // namespace sgalign
