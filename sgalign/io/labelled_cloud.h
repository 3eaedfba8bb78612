// LabelledCloud: a point cloud with 3RScan's per-point labels, the common in-memory form of a
// 3RScan labelled mesh (labels.instances.align.annotated.v2.ply) and of the reference
// implementation's sub-scan dump (data.npy). Loaders turn it into per-object clouds.
//
// A plain value; no shared state.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "sgalign/core/scene_graph.h"

namespace sgalign {

// Each label vector is either empty (the source has no such label: unknown) or holds one entry
// per point, in point order. object_id 0 means "unlabelled" in 3RScan.
struct LabelledCloud {
  PointCloud points;
  std::vector<std::int32_t> object_id;  // instance id of the point (the scene graph's object id)
  std::vector<std::int32_t> global_id;  // 3RScan class id
  std::vector<std::uint8_t> nyu40;
  std::vector<std::uint8_t> eigen13;
  std::vector<std::uint8_t> rio27;

  std::size_t size() const { return points.size(); }
};

// The labelled cloud of a scene graph. Uses graph.scan_cloud when it is present and carries
// object_ids (points keep their ids; ids of objects absent from the graph are kept, their class
// labels are 0); otherwise concatenates the objects' points in object order, each point taking
// its object's id. global_id, nyu40, eigen13 and rio27 are always filled (one per point) from
// the owning object's metadata; values outside 0..255 for the one-byte labels become 0. rgb is
// kept when the source cloud has colour (for concatenation: when every object has colour).
LabelledCloud LabelledCloudFromSceneGraph(const SceneGraph& graph);

// The scene graph of a labelled cloud that comes without objects.json: one object per distinct
// non-zero object_id (ascending), with that id's points; the object's global_id, nyu40, eigen13
// and rio27 are the most frequent values among its points (0 when unknown) and its label is
// the class name of those ids (ObjectLabelFromClassIds, class_names.h: NYU40, else RIO27, else
// Eigen13, else "object-<global_id>", else "object"). No relationships. The whole cloud is kept
// as scan_cloud. Not validated: the caller validates.
SceneGraph SceneGraphFromLabelledCloud(const LabelledCloud& cloud, std::string scene_id);

}  // namespace sgalign
