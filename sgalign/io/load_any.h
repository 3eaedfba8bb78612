// One entry point for the command-line tool and the client: load whatever a path holds. Start
// here to read scene graphs from files; docs/file-formats.md lists the rules.
//
// Detection is by content (the first bytes), not by extension:
//   "ply" first line       -> a labelled PLY (vertex element has objectId): one scene, or a
//                             plain PLY (no objectId): a point cloud only
//   "\x93NUMPY" magic      -> a structured data.npy (one scene), or a float array of shape
//                             (N, 3) (a point cloud only)
//   JSON with "scans"      -> 3DSSG objects.json (or relationships.json): relationships.json is
//                             taken from the same folder, each scan's cloud from
//                             <root>/<scan>/labels.instances.align.annotated.v2.ply or
//                             <root>/<scan>/data.npy, roots tried in this order: the JSON's
//                             folder D, D/scans, D/scenes, D/.., D/../scans, D/../scenes,
//                             D/../3RScan. A scan with no cloud under any root is loaded as a
//                             graph only (objects without points; a note says so), its objects
//                             boxed from <root>/<scan>/semseg.v2.json when that exists.
//   JSON with "nodes" and "links" or "edges" arrays
//                          -> networkx node-link JSON (node_link.h): one graph-only scene
//   other JSON             -> the project's scene-graph format (docs/scene-graph-format.md)
// Scenes from a labelled PLY or data.npy are named after the scan folder when the file has its
// standard name, else after the file's stem; their objects are labelled with the class name of
// their NYU40 id (else RIO27, else Eigen13, else "object-<globalId>"; class_names.h).
//
// Every scene is validated with `limits`; point clouds are checked for non-finite and absurd
// coordinates. Failure: a Status whose message names the file. Thread-safety: no shared state.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "sgalign/core/scene_graph.h"
#include "sgalign/core/status.h"
#include "sgalign/core/validation.h"

namespace sgalign {

// Values of LoadedInput::format.
inline constexpr std::string_view kFormatSceneGraphJson = "sgalign-json";
inline constexpr std::string_view kFormatRScan = "3dssg";
inline constexpr std::string_view kFormatNodeLink = "node-link";
inline constexpr std::string_view kFormatLabelledPly = "labelled-ply";
inline constexpr std::string_view kFormatPly = "ply";
inline constexpr std::string_view kFormatSubscanNpy = "data-npy";
inline constexpr std::string_view kFormatPointsNpy = "npy-points";

struct LoadedInput {
  std::string path;
  std::string format;               // one of the kFormat* values
  std::vector<SceneGraph> scenes;   // empty for cloud-only inputs
  std::optional<PointCloud> cloud;  // set for cloud-only inputs
  std::vector<std::string> notes;   // what the loader inferred, e.g. which files it used
};

StatusOr<LoadedInput> LoadAnyInput(const std::filesystem::path& path,
                                   const ValidationLimits& limits = {});

}  // namespace sgalign
