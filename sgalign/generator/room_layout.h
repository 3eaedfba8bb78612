// Room layouts: a rectangular room of one type (bedroom, living room, kitchen, office, bathroom,
// corridor) with floor, wall segments, ceiling, doors, windows and 10-60 objects placed so that
// nothing intersects: furniture against walls or in groups (a table with identical chairs, a bed
// with identical pillows and nightstands, a row of identical kitchen cabinets ...), small things
// on tables, shelves, beds and sofas, pictures and curtains on the walls, clutter on the floor.
//
// Frame of a room: x in [0, width], y in [0, depth], z up, floor at z = 0. Each placed object
// records what supports it and with which predicate, so that relationships follow the geometry.
//
// Thread-safety: pure functions of the Rng; rooms are plain values.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "sgalign/generator/object_designs.h"
#include "sgalign/generator/random.h"

namespace sgalign::generator {

struct PlacedObject {
  std::int32_t id = 0;
  DesignPtr design;
  Label label = Label::kObject;  // the annotated label; a rescan may relabel the object
  Eigen::Isometry3f pose = Eigen::Isometry3f::Identity();  // design frame -> room frame
  std::int32_t support_id = 0;   // what it rests on or hangs on (0: nothing)
  int support_predicate = 0;     // index in kPredicates of (this -> support), 0 when none
  int surface_index = -1;        // which support surface of the supporting design
  int wall_side = -1;            // 0..3 for things on or against a wall side

  Eigen::AlignedBox3f WorldBounds() const;
};

// A piece of unannotated clutter: a surface a sensor sees that no annotator labelled (things on the
// floor, cables, scanning debris). Its points carry object id 0, as 4-9 % of a real sub-scan's
// points do (benchmark.md). A closed block: it hides the floor under it.
struct ClutterPiece {
  std::vector<Primitive> parts;                             // piece frame, base at z = 0
  Eigen::Isometry3f pose = Eigen::Isometry3f::Identity();  // piece frame -> room frame
};

struct Room {
  RoomType type = RoomType::kLivingRoom;
  float width = 4.0F;
  float depth = 4.0F;
  float height = 2.6F;
  std::vector<PlacedObject> objects;
  // Viewpoint for left/right/front/behind (3DSSG annotates them as seen from a viewer): inside
  // the room near the entrance, looking in. x right, y forward, z up (room frame).
  Eigen::Isometry3f viewpoint = Eigen::Isometry3f::Identity();
  std::vector<ClutterPiece> clutter;  // unannotated, kept by rescans

  const PlacedObject* Find(std::int32_t id) const;
  std::int32_t MaxId() const;
};

struct LayoutParams {
  // Objects per scan (walls, floor and ceiling included), a log-normal split at its median so
  // that the 10th/50th/90th percentiles are those of real 3RScan scans: 12 / 27 / 48.
  double median_objects = 27.0;
  double log_sigma_below = 0.63;
  double log_sigma_above = 0.45;
  int min_objects = 10;
  int max_objects = 64;
  // Harder benchmarks (0 in the standard one, which then draws nothing more): per filler slot,
  // the probability of a set of 2-6 identical copies (chairs, cabinets, boxes, pillows) and of a
  // piece of plain clutter (a grey or white box-like "object" without distinctive parts).
  double duplicate_set_probability = 0.0;
  double plain_clutter_probability = 0.0;
};

// Unannotated clutter (ClutterPiece): a Poisson number of pieces per square metre of floor, each a
// low box or two of min_size..max_size across, placed on the free floor.
struct ClutterParams {
  double pieces_per_m2 = 0.5;
  float min_size = 0.06F;
  float max_size = 0.40F;
};

RoomType DrawRoomType(Rng& rng);
int DrawObjectCount(RoomType type, const LayoutParams& params, Rng& rng);

// A complete room: structure first, then the room type's furniture program, then small objects
// and clutter until the object count drawn for it (or the free space) is used up. Object ids are
// a random permutation of 1..N.
Room GenerateRoom(RoomType type, const LayoutParams& params, Rng& rng);

// Adds ClutterParams' pieces to room.clutter where they intersect no object (nothing when
// pieces_per_m2 is 0).
void AddUnannotatedClutter(Room& room, const ClutterParams& params, Rng& rng);

// Placement checks used by the layout and by rescans (moving or adding objects).
// True when `candidate` (pose + design) stays inside the room and intersects no object of the
// room other than those in `ignore_ids` (its support, itself).
bool FitsInRoom(const Room& room, const PlacedObject& candidate,
                const std::vector<std::int32_t>& ignore_ids);

// The pose that puts `design` on surface `surface_index` of `support` at (u, v) in [-1, 1]^2 of
// the surface rectangle, rotated by `yaw` about z.
Eigen::Isometry3f PoseOnSurface(const PlacedObject& support, int surface_index,
                                const ObjectDesign& design, float u, float v, float yaw);

// The predicate an object takes for resting on a support surface ("standing on"/"lying on").
int RestingPredicate(const ObjectDesign& design, const ObjectDesign& support, Rng& rng);

}  // namespace sgalign::generator
