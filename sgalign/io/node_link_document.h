// Internal to the io module: node-link JSON (node_link.h) recognised in and read from an already
// parsed JSON document, so that LoadAnyInput parses a file once. Same contract as
// ParseNodeLinkJson.
#pragma once

#include <string_view>

#include <nlohmann/json.hpp>

#include "sgalign/core/status.h"
#include "sgalign/core/validation.h"
#include "sgalign/io/node_link.h"

namespace sgalign {

// A JSON object with a "nodes" array and a "links" or "edges" array.
bool IsNodeLinkDocument(const nlohmann::json& doc);

StatusOr<NodeLinkScene> SceneFromNodeLinkDocument(const nlohmann::json& doc,
                                                  std::string_view fallback_scene_id,
                                                  const ValidationLimits& limits);

}  // namespace sgalign
