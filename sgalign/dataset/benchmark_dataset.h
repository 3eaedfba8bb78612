// Start here to use a generated (or real, pre-processed the same way) benchmark: loads one split
// of sub-scenes with their scene graphs and points, the overlapping pairs with their anchors,
// the non-overlapping pairs and the "moved" transforms, for the ground-truth graphs or any of the
// noise sets (docs/benchmark-data.md).
//
//   SGALIGN_ASSIGN_OR_RETURN(BenchmarkSplit test, LoadBenchmarkSplit(root, "test"));
//   for (const SubscenePair& p : test.pairs) {
//     const SceneGraph& src = test.subscenes[test.index.at(p.src_id)];  ...
//
// Every file goes through the project's loaders (sgalign/io): 3DSSG objects.json /
// relationships.json and data.npy, exactly as real 3RScan-derived data would.
//
// Failure: a Status naming the file (NOT_FOUND for a missing file or a split without the noise
// set, INVALID_ARGUMENT / DATA_LOSS for bad content, also when a pair names a sub-scene the split
// does not have). Nothing partial is returned.
// Thread-safety: the functions hold no state; results are plain values.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>

#include "sgalign/core/scene_graph.h"
#include "sgalign/core/status.h"

namespace sgalign {

// Which scene graphs of the sub-scenes to load: ground truth, one of the paper's semantic-noise
// scenarios (i)-(v) or the predicted graphs (validation and test splits).
enum class GraphSet {
  kGroundTruth,
  kRelationshipsRemoved,            // (i)
  kObjectsRemoved,                  // (ii)
  kRelationshipsAndObjectsRemoved,  // (iii)
  kWrongLabels,                     // (iv)
  kWrongLabelsAndRelationships,     // (v)
  kPredicted,
};

// "gt", "rel_removed", "obj_removed", "rel_obj_removed", "wrong_labels", "wrong_labels_rels",
// "predicted" (the folder names of the layout).
std::string_view GraphSetName(GraphSet set);
// The set of a name above; INVALID_ARGUMENT for another.
StatusOr<GraphSet> GraphSetFromName(std::string_view name);

struct SubscenePair {
  std::string src_id, ref_id;
  double overlap = 0;
  std::vector<std::int32_t> anchor_ids;  // objects present in both (the ground-truth matches)
};

struct BenchmarkSplit {
  std::string split;
  std::vector<SceneGraph> subscenes;                      // in the split's list order
  std::unordered_map<std::string, std::size_t> index;     // sub-scene id -> position
  std::vector<SubscenePair> pairs;                        // overlapping pairs
  std::vector<SubscenePair> non_overlapping_pairs;        // sub-scenes of different rooms
  std::unordered_map<std::string, Eigen::Matrix4f> moved_transforms;  // "moved" setting
  // Sub-scene id -> its room (the reference scan of its scan, 3RScan/3RScan.json), the unit of
  // the report's confidence intervals; empty where the data set has no scan index.
  std::unordered_map<std::string, std::string> rooms;
};

// The room of a sub-scene of `split`; where the split does not know it, the sub-scene's scan
// ("<scan>_<k>" -> "<scan>").
std::string RoomOf(const BenchmarkSplit& split, const std::string& subscene_id);

struct BenchmarkLoadOptions {
  bool keep_scan_cloud = true;  // each sub-scene's whole cloud as SceneGraph::scan_cloud
};

// Loads split "train", "val" or "test" from a benchmark root. For noise sets where objects were
// removed, each pair's anchors are filtered to the objects still present in both graphs (a pair
// left without anchors is dropped); for the predicted set the anchors are those of the predicted
// instances (subscenes/predicted/anchors_<split>.json). Sub-scene points are in the scan's frame
// (the "same frame" setting); apply moved_transforms with TransformedSceneGraph for "moved".
StatusOr<BenchmarkSplit> LoadBenchmarkSplit(const std::filesystem::path& root,
                                            std::string_view split,
                                            GraphSet set = GraphSet::kGroundTruth,
                                            const BenchmarkLoadOptions& options = {});

// The "moved" setting: every point of the graph (objects and scan cloud) mapped by the rigid
// transform T (p -> R p + t). Labels, attributes and relationships are unchanged.
SceneGraph TransformedSceneGraph(const SceneGraph& graph, const Eigen::Matrix4f& transform);

// The whole scans of a split (3RScan/<scan>/labels.instances.align.annotated.v2.ply with
// 3DSSG/objects.json and relationships.json), in the split's list order, e.g. as prior maps.
StatusOr<std::vector<SceneGraph>> LoadBenchmarkScans(const std::filesystem::path& root,
                                                     std::string_view split,
                                                     const BenchmarkLoadOptions& options = {});

// One rescan of 3RScan/3RScan.json: the transform that maps it onto its reference scan and what
// changed, by object id (shared across the scans of a room).
struct RescanInfo {
  std::string scan_id;
  std::string reference_id;
  Eigen::Matrix4f to_reference = Eigen::Matrix4f::Identity();
  std::vector<std::int32_t> moved, removed, added, relabelled;
  std::unordered_map<std::int32_t, Eigen::Matrix4f> moved_transforms;  // reference frame
};
struct ScanIndexEntry {
  std::string reference_id;
  std::string split;
  std::string room_type;
  std::vector<RescanInfo> rescans;
};
StatusOr<std::vector<ScanIndexEntry>> LoadScanIndex(const std::filesystem::path& root);

// Ids listed one per line (splits/<split>_scans.txt, subscenes/<split>_subscenes.txt); blank
// lines ignored.
StatusOr<std::vector<std::string>> ReadIdList(const std::filesystem::path& file);
// A pair file (anchors_<split>.json, nonoverlapping_<split>.json): a list of
// {"src", "ref", "overlap", "anchorIds"}.
StatusOr<std::vector<SubscenePair>> ReadPairFile(const std::filesystem::path& file);

}  // namespace sgalign
