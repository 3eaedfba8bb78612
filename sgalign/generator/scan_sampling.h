// One scan of a room: the labelled point cloud a 3RScan mesh would give (vertices on the visible
// surfaces with sensor noise and colour) and the scene graph (objects with their points, labels,
// class ids, attributes, relationships), in the scan's own coordinate frame.
//
// Surfaces hidden by a solid part of another object (the floor under a rug or a bed, the wall
// behind a picture or a cabinet, a table top under a box) carry no points, as in a real
// reconstruction.
//
// Thread-safety: pure functions of their inputs and the Rng.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "sgalign/core/scene_graph.h"
#include "sgalign/generator/random.h"
#include "sgalign/generator/room_layout.h"

namespace sgalign::generator {

struct ScanSamplingParams {
  // Vertices of a decimated mesh grow sub-linearly with an object's surface area A (flat areas
  // keep few vertices, edges and small parts many): N = vertices_per_m2 * A^area_exponent, i.e.
  // a density of vertices_per_m2 * A^(area_exponent - 1). Calibrated to the real sub-scene
  // statistics of benchmark.md (points per object median 250-925, maximum 2k-4k).
  float vertices_per_m2 = 1150.0F;
  float area_exponent = 0.77F;
  float structure_factor = 0.7F;     // walls, floor and ceiling are planes: decimated further
  float position_noise = 0.005F;     // m (Gaussian, per axis)
  float brightness = 1.0F;           // lighting of this scan (rescans differ)
  float carve_margin = 0.015F;       // m
  int min_points_per_object = 5;
  // Harder benchmarks (1 and 0 in the standard one, which then draws nothing more): small
  // objects (things resting on furniture) get their vertex count scaled by small_object_density
  // and their position noise by small_object_noise; each annotated attribute word is dropped
  // with attribute_drop, and a colour word is replaced by another colour with
  // attribute_color_confusion (per object and scan, as rescans are annotated separately).
  float small_object_density = 1.0F;
  float small_object_noise = 1.0F;
  double attribute_drop = 0.0;
  double attribute_color_confusion = 0.0;
};

// The 3RScan instance colour of an object id ("ply_color"), fixed per id.
std::string InstanceColor(std::int32_t id);

// Samples the room and returns its scene graph in the scan frame: objects (points, label,
// attributes, class ids), `relationships`, and the scan cloud with the instance id of every
// point (objects' points concatenated in object order).
SceneGraph SampleScan(const std::string& scan_id, const Room& room,
                      const Eigen::Isometry3f& scan_from_room,
                      const std::vector<Relationship>& relationships,
                      const ScanSamplingParams& params, Rng& rng);

}  // namespace sgalign::generator
