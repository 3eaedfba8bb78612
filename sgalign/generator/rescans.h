// Rescans: the same room scanned again later, with changes, as 3RScan's reference scan +
// rescans. Between two scans objects are moved (rigidly, with what stands on them), removed,
// added, or relabelled (the annotation of an object changes to a similar class); each rescan
// is captured in its own coordinate frame, with the transform that maps it onto the reference.
//
// Thread-safety: pure functions of their inputs and the Rng.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "sgalign/generator/random.h"
#include "sgalign/generator/room_layout.h"

namespace sgalign::generator {

struct MovedObject {
  std::int32_t id = 0;
  Eigen::Matrix4f transform = Eigen::Matrix4f::Identity();  // reference pose -> rescan pose, room frame
};

struct RelabelledObject {
  std::int32_t id = 0;
  std::string from;
  std::string to;
};

// What changed from the reference scan to a rescan, by object id (ids are shared across the
// scans of a room; added objects get new ids).
struct RescanChanges {
  std::vector<MovedObject> moved;
  std::vector<std::int32_t> removed;
  std::vector<std::int32_t> added;
  std::vector<RelabelledObject> relabelled;
};

struct RescanParams {
  double move_fraction = 0.18;      // of the movable objects
  double remove_fraction = 0.07;
  double max_added = 3;
  double relabel_fraction = 0.03;
  float max_move = 1.0F;            // m
};

struct Rescan {
  Room room;               // the room at rescan time (room frame)
  RescanChanges changes;
};

// The room at a later time. Objects resting on a moved or removed object move or go with it.
Rescan MakeRescan(const Room& reference, const RescanParams& params, Rng& rng);

// A scan's own frame: a rotation about gravity and a translation of a few metres relative to the
// room frame (3RScan scans start wherever the device was switched on).
Eigen::Isometry3f RandomScanFrame(Rng& rng);

}  // namespace sgalign::generator
