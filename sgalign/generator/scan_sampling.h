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
#include "sgalign/generator/shapes.h"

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
  float small_object_density = 1.0F;  // vertex count factor of small objects (things on furniture)
  float small_object_noise = 1.0F;    // position noise factor of small objects
  // Annotation (per object and scan, as rescans are annotated separately): the annotator gives
  // no attribute word at all with empty_annotation, otherwise drops each word of the design with
  // attribute_drop and replaces a colour word by another colour with attribute_color_confusion.
  // Calibrated to real 3DSSG (benchmark.md): 18 % of objects without a word, 59 % with a bag of
  // words unique in their scan, 76 % unique by label and bag.
  double empty_annotation = 0.10;
  double attribute_drop = 0.35;
  double attribute_color_confusion = 0.0;
};

// A closed block of a room (in the room frame) that hides the surfaces of other objects inside it.
struct SolidBlock {
  std::int32_t owner = 0;  // object id; 0 for unannotated clutter
  OrientedBox box;
  Eigen::AlignedBox3f bounds;  // of the box, grown by the carve margin
};
std::vector<SolidBlock> SolidBlocks(const Room& room, float carve_margin);

// The sensor parameters of one object's surface (density by area, noise, lighting).
SamplingParams ObjectSampling(const std::vector<Primitive>& parts, bool structural, bool small,
                              const ScanSamplingParams& params);

// Samples parts (at pose, room frame) and keeps the samples no solid block of another owner
// hides. Appends to out.
void SampleVisibleSurface(const std::vector<Primitive>& parts, const Eigen::Isometry3f& pose,
                          const SamplingParams& sampling, const std::vector<SolidBlock>& solids,
                          std::int32_t owner, float carve_margin, Rng& rng,
                          std::vector<SurfaceSample>& out);

// The 3RScan instance colour of an object id ("ply_color"), fixed per id.
std::string InstanceColor(std::int32_t id);

// Samples the room and returns its scene graph in the scan frame: objects (points, label,
// attributes, class ids), `relationships`, and the scan cloud with the instance id of every
// point (objects' points concatenated in object order, then the unannotated clutter's with id 0).
SceneGraph SampleScan(const std::string& scan_id, const Room& room,
                      const Eigen::Isometry3f& scan_from_room,
                      const std::vector<Relationship>& relationships,
                      const ScanSamplingParams& params, Rng& rng);

}  // namespace sgalign::generator
