// The project's own JSON scene-graph format, "sgalign-scene-graph" version 1, specified in
// docs/scene-graph-format.md. A file holds either one scene object or a collection
// {"format": "sgalign-scene-graph", "version": 1, "scenes": [...]}. Points are packed flat
// arrays ("xyz": [x0, y0, z0, x1, ...]); an object without points (a graph-only scene) may
// carry "centroid": [x, y, z] and "box": {"centre", "size", "rotation" (9 numbers, row by row;
// optional, identity)}; relationships are [subject, object, predicate] with the predicate as an
// index into kPredicates or as its name.
//
// Readers reject unknown keys (a typo must not silently drop data), validate every scene with
// ValidateSceneGraph(limits), reject duplicate scene ids, and never return partial results.
// Failure: INVALID_ARGUMENT (syntax, types, values), RESOURCE_EXHAUSTED (sizes over limits),
// UNIMPLEMENTED (another format version), NOT_FOUND / UNAVAILABLE (files); messages name the
// file (file functions), the scene and the object or relationship.
// Writers always produce the collection form; output is deterministic (same graphs, same bytes).
// Thread-safety: no shared state.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "sgalign/core/scene_graph.h"
#include "sgalign/core/status.h"
#include "sgalign/core/validation.h"

namespace sgalign {

inline constexpr std::string_view kSceneGraphFormatName = "sgalign-scene-graph";
inline constexpr int kSceneGraphFormatVersion = 1;

StatusOr<std::vector<SceneGraph>> ParseSceneGraphJson(std::string_view text,
                                                      const ValidationLimits& limits = {});
StatusOr<std::vector<SceneGraph>> ReadSceneGraphJson(const std::filesystem::path& file,
                                                     const ValidationLimits& limits = {});

// Coordinates are written as the shortest decimal text that reads back to the same float;
// predicates by name; 3RScan metadata, "centroid", "box" (its "rotation" unless identity) and
// "xyz" only where set (non-zero, non-empty). A non-finite coordinate is written as null (which
// the reader rejects).
std::string SceneGraphsToJson(const std::vector<SceneGraph>& scenes);

// As SceneGraphsToJson, written atomically; INVALID_ARGUMENT (nothing written) when a scene has a
// non-finite coordinate or a predicate index outside kPredicates.
Status WriteSceneGraphJson(const std::filesystem::path& file,
                           const std::vector<SceneGraph>& scenes);

}  // namespace sgalign
