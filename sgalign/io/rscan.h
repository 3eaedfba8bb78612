// 3RScan / 3DSSG files (method.md section 1; docs/file-formats.md): objects.json,
// relationships.json, the per-scan labelled clouds (labels.instances.align.annotated.v2.ply,
// or the reference implementation's data.npy) and 3RScan's per-scan segmentation file
// semseg.v2.json (object boxes, for scans loaded without a cloud).
//
// objects.json:       {"scans": [{"scan": id, "objects": [{"id": "12", "global_id": "5",
//                     "label": "chair", "nyu40": "5", "eigen13": "..", "rio27": "..",
//                     "ply_color": "#aec7e8", "attributes": {"color": ["white"], ...},
//                     "affordances": [...]}]}]}
//                     ids and class numbers are JSON strings in the real files; numbers are
//                     accepted too. Unknown keys are ignored.
// relationships.json: {"scans": [{"scan": id, "relationships": [[subject, object,
//                     predicate_index, "predicate name"], ...]}]}; index and name must agree
//                     with kPredicates. Unknown keys ("split", "objects") are ignored; a scan
//                     listed several times has the union of its relationships (duplicates once).
// semseg.v2.json:     {"segGroups": [{"id": 12, "objectId": 12, "label": "chair", "obb":
//                     {"centroid": [x, y, z], "axesLengths": [a, b, c], "normalizedAxes":
//                     [axis 0 xyz, axis 1 xyz, axis 2 xyz]}, ...}]}; unknown keys are ignored.
//
// Failure: a Status naming the file, the scan and the entry (INVALID_ARGUMENT for bad content,
// NOT_FOUND for a missing file, RESOURCE_EXHAUSTED over limits). Nothing partial is returned.
// Writers replace their target atomically. Thread-safety: no shared state; cloud_for_scan is
// called from the calling thread only.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "sgalign/core/scene_graph.h"
#include "sgalign/core/status.h"
#include "sgalign/core/validation.h"

namespace sgalign {

inline constexpr std::string_view kRScanLabelledMeshFile =
    "labels.instances.align.annotated.v2.ply";
inline constexpr std::string_view kSubscanDumpFile = "data.npy";
inline constexpr std::string_view kRScanSemsegFile = "semseg.v2.json";

// Writes the scans' objects in the real 3DSSG style (ids and class numbers as strings,
// attributes, affordances, ply_color); point clouds are not part of objects.json.
Status WriteRScanObjectsJson(const std::filesystem::path& file,
                             const std::vector<SceneGraph>& scans);
// Writes [subject, object, predicate index, predicate name] per relationship (ids as numbers).
// A predicate index outside kPredicates is INVALID_ARGUMENT.
Status WriteRScanRelationshipsJson(const std::filesystem::path& file,
                                   const std::vector<SceneGraph>& scans);

struct RScanLoadOptions {
  bool keep_scan_cloud = true;  // keep the whole labelled cloud as SceneGraph::scan_cloud
  ValidationLimits limits;
};

// Builds one SceneGraph per scan listed in objects.json, in file order. Each object's points
// are the points of the scan's labelled cloud whose objectId equals the object's id; points of
// ids absent from objects.json belong to no object (they stay in scan_cloud). cloud_for_scan
// gives the cloud file of a scan: a .npy is read as data.npy (ReadSubscanNpy), anything else
// as a labelled PLY (ReadLabelledPly). An empty path means "no cloud": the scan is loaded as a
// graph only (objects without points or placement, no scan_cloud; relationships as usual). A
// named cloud file that does not exist is NOT_FOUND naming the scan and the file.
// relationships_json may be empty: no relationships. Every graph is validated with
// options.limits (an object with zero points is an error only when limits.require_points is
// set). Scan ids must be usable as a folder name (no '/', not "." or "..").
StatusOr<std::vector<SceneGraph>> LoadRScanScenes(
    const std::filesystem::path& objects_json, const std::filesystem::path& relationships_json,
    const std::function<std::filesystem::path(const std::string& scan_id)>& cloud_for_scan,
    const RScanLoadOptions& options = {});

// The oriented boxes of a 3RScan semseg.v2.json by object id ("objectId", else "id"): centre =
// obb.centroid, size = obb.axesLengths (full extents), rotation columns = obb.normalizedAxes.
// Axes off a rotation by rounding (|A^T A - I| up to 0.01 per entry) are re-orthonormalised; a
// left-handed set has its third axis negated (the same box). Groups without "obb" are skipped.
// INVALID_ARGUMENT naming the file and the group for anything else: no "segGroups" array, a
// value of the wrong shape, negative or non-finite lengths, axes that are not orthonormal, an
// object id listed twice. NOT_FOUND / UNAVAILABLE when the file is missing / unreadable.
StatusOr<std::map<std::int32_t, ObjectBox>> ReadRScanSemsegBoxes(const std::filesystem::path& file);

// The cloud of a scan under a standard 3RScan root: <root>/<scan>/labels.instances.align
// .annotated.v2.ply if it exists, else <root>/<scan>/data.npy if that exists, else the PLY
// path (so that the error names the file a user expects).
std::filesystem::path RScanCloudPath(const std::filesystem::path& scans_root,
                                     const std::string& scan_id);

// LoadRScanScenes with clouds found by RScanCloudPath(scans_root, scan).
StatusOr<std::vector<SceneGraph>> LoadRScanRoot(const std::filesystem::path& objects_json,
                                                const std::filesystem::path& relationships_json,
                                                const std::filesystem::path& scans_root,
                                                const RScanLoadOptions& options = {});

}  // namespace sgalign
