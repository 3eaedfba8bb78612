// networkx's node-link JSON (networkx.readwrite.json_graph.node_link_data), the usual way a
// Python tool hands a scene graph over: a graph-only scene (objects with a label, attributes and
// at most a centroid and a box; no points). docs/file-formats.md lists the rules.
//
//   {"directed": true, "multigraph": false, "graph": {"scene_id": "office"},
//    "nodes": [{"id": 1, "label": "chair", "centroid": [x, y, z],
//               "bbox": {"min": [..], "max": [..]}, "attributes": {"color": ["red"]}}, ...],
//    "links": [{"source": 1, "target": 2, "predicate": "standing on"}, ...]}
//
// Reading (one scene per file):
//   nodes  "id" an integer or a string; when not all are 32-bit integers the objects are
//          numbered 1..n in file order (and a note says so). Label: the first present of
//          "label", "name", "semantic_label", "class", "category": a string, or a class number
//          (its NYU40 name when within 1..40, which also sets SceneObject::nyu40, else
//          "class-<n>"); required. Centroid: the first present of "centroid", "position", "pos",
//          "center", "centre" ([x, y, z]). Box: "bbox", "bounding_box" or "box", either
//          {"min": [..], "max": [..]} (axis-aligned) or {"centre" | "center": [..],
//          "size" | "extent" | "dimensions": [..], "rotation": [9 numbers, row by row]
//          (optional, identity)}. "attributes": an object of kind -> words (a single string is
//          one word) or a list of words (kind "other"). "global_id", "nyu40", "eigen13",
//          "rio27": integers, optional. Other keys are ignored.
//   links  "links", or "edges" (networkx >= 3.4), not both. "source" and "target" name nodes by
//          id. Predicate: the first present of "predicate", "relation", "label", "type": a 3DSSG
//          predicate name (case-insensitive, '_' for ' ') or index (predicates.h). Other names
//          (geometric edge types such as "spatial", "near", "adjacent", "interlayer") and links
//          without one are predicate 0 ("none"), counted in one note. An identical triple is
//          kept once; multigraph keys are ignored.
//   graph  "directed": false (or absent, as networkx reads it) adds every link in both
//          directions. Scene id: graph.scene_id, else graph.name, else the caller's fallback
//          (the file's stem for ReadNodeLinkJson).
// Every scene is validated with ValidateSceneGraph(limits). Failure: INVALID_ARGUMENT naming
// the node (by its id in the file) or the link (by its index), RESOURCE_EXHAUSTED over limits;
// file functions' messages start with the path. Nothing partial is returned.
//
// Writing: {"directed": true, "multigraph": true, "graph": {"scene_id": ..}, "nodes", "links"}
// with the keys above ("label", "attributes", "centroid", "box" as centre/size/rotation, the
// 3RScan class ids where non-zero) and "predicate" by name plus a networkx "key" per link.
// Points are not written: an object with points but no centroid gets its points' mean as
// "centroid". Deterministic (same scene, same bytes). Thread-safety: no shared state.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "sgalign/core/scene_graph.h"
#include "sgalign/core/status.h"
#include "sgalign/core/validation.h"

namespace sgalign {

struct NodeLinkScene {
  SceneGraph scene;
  std::vector<std::string> notes;  // what the reader inferred (renumbered ids, "none" links)
};

StatusOr<NodeLinkScene> ParseNodeLinkJson(std::string_view text, std::string_view fallback_scene_id,
                                          const ValidationLimits& limits = {});
StatusOr<NodeLinkScene> ReadNodeLinkJson(const std::filesystem::path& file,
                                         const ValidationLimits& limits = {});

std::string SceneGraphToNodeLinkJson(const SceneGraph& scene);

// As SceneGraphToNodeLinkJson, written atomically (file_io.h); INVALID_ARGUMENT (nothing
// written) for a non-finite coordinate or a predicate index outside kPredicates.
Status WriteNodeLinkJson(const std::filesystem::path& file, const SceneGraph& scene);

}  // namespace sgalign
