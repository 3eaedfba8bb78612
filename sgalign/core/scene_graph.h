// The scene-graph model: objects with labels, attributes and points; directed relationships
// between them; an optional raw scan cloud. Start here to understand sgalign's data.
//
// A SceneGraph is a plain value. It is not validated on construction; call ValidateSceneGraph()
// (validation.h) on anything that came from outside the process. Loaders validate for you.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace sgalign {

using Rgb = std::array<std::uint8_t, 3>;

// Points in metres. rgb is either empty (no colour) or has one entry per point.
struct PointCloud {
  std::vector<Eigen::Vector3f> xyz;
  std::vector<Rgb> rgb;

  std::size_t size() const { return xyz.size(); }
  bool empty() const { return xyz.empty(); }
  bool has_color() const { return !rgb.empty(); }
};

// Attribute words grouped by kind (3DSSG kinds: color, shape, material, texture, state, size,
// lexical, other). Ordered maps keep every writer's output deterministic.
using AttributeMap = std::map<std::string, std::vector<std::string>>;

// The 3DSSG attribute kinds, in the order the project uses when flattening them.
inline constexpr std::array<const char*, 8> kAttributeKinds = {
    "color", "shape", "material", "texture", "state", "size", "lexical", "other"};

// An oriented bounding box: its centre, its full extents along its own axes, and the rotation
// whose columns are those axes (world <- box; orthonormal, determinant +1).
struct ObjectBox {
  Eigen::Vector3f centre = Eigen::Vector3f::Zero();
  Eigen::Vector3f size = Eigen::Vector3f::Zero();  // metres, >= 0
  Eigen::Matrix3f rotation = Eigen::Matrix3f::Identity();
};

struct SceneObject {
  std::int32_t id = 0;  // instance id, unique within its scene graph
  std::string label;    // semantic label, e.g. "chair"
  AttributeMap attributes;
  PointCloud points;  // the object's own points; empty in a graph-only scene
  // Where an object without points is (graph-only scenes: annotations without clouds, Hydra-
  // style graphs): its centroid and, when known, its box. Both may be unset (a graph with no
  // geometry at all); an object with points is placed by its points.
  std::optional<Eigen::Vector3f> centroid;
  std::optional<ObjectBox> box;

  // 3RScan metadata, kept so that real files round-trip. 0 / empty when unknown.
  std::int32_t global_id = 0;  // 3RScan class id ("global_id")
  std::int32_t nyu40 = 0;
  std::int32_t eigen13 = 0;
  std::int32_t rio27 = 0;
  std::string ply_color;  // "#rrggbb"
  std::vector<std::string> affordances;
};

// A directed edge: subject --predicate--> object. predicate indexes kPredicates (predicates.h).
struct Relationship {
  std::int32_t subject_id = 0;
  std::int32_t object_id = 0;
  std::int32_t predicate = 0;

  friend bool operator==(const Relationship&, const Relationship&) = default;
};

// The whole raw cloud of a scan, with the instance id of every point (0 = unlabelled).
struct ScanCloud {
  PointCloud points;
  std::vector<std::int32_t> object_ids;  // empty or one per point
};

struct SceneGraph {
  std::string scene_id;
  std::vector<SceneObject> objects;
  std::vector<Relationship> relationships;
  std::optional<ScanCloud> scan_cloud;
  // Optional: the content fingerprint (ComputeSceneFingerprint, pipeline/feature_cache.h) of a
  // scene that no longer changes, set once by its owner (the service's workers, for the scenes
  // they load from the content-addressed store), so that caches keyed by content do not hash
  // every point on every call. 0 = not set: computed per call. Whoever changes a scene that
  // carries one must reset it.
  std::uint64_t content_key = 0;

  // Returns the object with this id, or nullptr. Linear scan: build an index for hot loops.
  const SceneObject* FindObject(std::int32_t id) const;
  SceneObject* FindObject(std::int32_t id);
  std::size_t TotalObjectPoints() const;
  // No object has points: the scene is a graph only (objects placed by centroid or box, if
  // at all).
  bool IsGraphOnly() const;
};

// Where an object is: the mean of its points; else its centroid; else its box's centre; else
// unknown.
std::optional<Eigen::Vector3f> ObjectPosition(const SceneObject& object);

}  // namespace sgalign
