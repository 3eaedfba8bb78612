// A prior map from a finished mosaic: the placed scenes moved into the mosaic's frame and combined
// into one scene graph, so that a new scan can be localised in it (localization.h) like in a
// full scan.
//
// Fusion: an object seen by several scenes becomes one map object. Two objects are fused when a
// kept edge of the mosaic matched them (its registration's matches_used: the best candidate of
// each source object, only the candidates consistent with the verified transform when the edge
// was verified) and, with both scenes placed by the mosaic's poses, they share surface: at least
// `min_shared` of the smaller object's points (256 of them, spread) lie within `fuse_distance`
// of the other's (points, not centres: two partial views of one wall have centres metres apart;
// and not boxes alone: two walls meeting at a corner have boxes that touch). A cheap test first:
// their axis-aligned boxes, grown by `fuse_distance`, must intersect. Two views of one object
// that share no surface (two ends of a long wall) stay two map objects. With `same_label` (the
// default) the two must also carry the same label: a match between touching objects (a pillow and
// the bed it lies on) shares surface too. The matches are
// taken best score first; a match that would put two objects of one scene into one map object is
// skipped, so every map object has at most one member per scene. A fused object takes the label,
// attributes and metadata of its member with the most points, and the union of the members' points
// (voxel-downsampled to `fused_voxel` where more than one member contributes, since overlapping
// captures double the density). Relationships are the union of the members' relationships, renamed
// to map ids, without duplicates or self-loops (two related objects fused into one). Unplaced
// scenes contribute nothing. Map object ids are 1..M in the order of each map object's first member
// (scene index, then the scene's object order); `sources` says which scene objects each map id
// stands for.
//
// The map has no whole scan cloud (the scenes' clouds overlap and would double every surface);
// registration methods that need one use the objects' points.
//
// Errors (INVALID_ARGUMENT): poses.size() != scenes.size(), a null scene, a non-finite pose, an
// edge index outside the scenes, fuse_distance or fused_voxel not finite and > 0 (fused_voxel may
// be 0: no downsampling), min_shared outside [0, 1]; FAILED_PRECONDITION when no scene is placed.
// Pure function; thread-safe.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "sgalign/core/scene_graph.h"
#include "sgalign/core/status.h"
#include "sgalign/geometry/mosaic.h"

namespace sgalign {

struct MosaicMapConfig {
  float fuse_distance = 0.1F;  // metres between a point of one and the other object's points
  float min_shared = 0.2F;     // share of the smaller object's points that must lie that close
  bool same_label = true;      // and the two must carry the same label
  float fused_voxel = 0.02F;   // metres; 0 = keep every point of every member
};

// One scene object that a map object stands for.
struct MapObjectSource {
  int scene_index = 0;
  std::int32_t object_id = 0;
};

struct MosaicMap {
  SceneGraph map;  // in the mosaic's (origin scene's) frame
  // Per map object, in map.objects order: the scene objects it fuses (one or more).
  std::vector<std::vector<MapObjectSource>> sources;
  int fused_objects = 0;  // map objects with more than one member
  int placed_scenes = 0;
};

StatusOr<MosaicMap> BuildMosaicMap(std::span<const SceneGraph* const> scenes,
                                   std::span<const std::optional<Eigen::Matrix4f>> poses,
                                   std::span<const MosaicEdge> edges,
                                   const MosaicMapConfig& config = {});

}  // namespace sgalign
