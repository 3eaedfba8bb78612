// Relationships of a room, derived from its geometry and the objects' true properties, with the
// 41-predicate vocabulary of 3DSSG (sgalign/core/predicates.h):
//   support     standing on, lying on, hanging on, attached to, supported by, standing in,
//               build in, cover (from how each object was placed);
//   spatial     left, right, front, behind (as seen from the room's viewpoint), close by,
//               higher than, lower than, bigger than, smaller than;
//   comparative same color, same shape, same object type, same texture, same material,
//               same state, brighter than, darker than, more comfortable than, belonging to.
// Every candidate fact is true of the room; a scan keeps a random subset of them so that there
// are 10-13 relationships per object with the predicate shares of real 3DSSG (benchmark.md).
// Inverse predicates (left/right, front/behind, brighter/darker, higher/lower, bigger/smaller)
// and symmetric ones (same ..., close by) are kept in both directions together.
//
// Thread-safety: pure functions of their inputs and the Rng.
#pragma once

#include <vector>

#include "sgalign/core/scene_graph.h"
#include "sgalign/generator/random.h"
#include "sgalign/generator/room_layout.h"

namespace sgalign::generator {

struct RelationshipParams {
  double min_per_object = 10.0;
  double max_per_object = 13.0;
  float neighbour_distance = 2.0F;   // m between centres, for spatial predicates
  float close_by_gap = 0.45F;        // m between bounding boxes
  float lateral_margin = 0.15F;      // m, left/right/front/behind need at least this offset
  float luminance_gap = 0.22F;       // brighter/darker than
  float size_ratio = 3.0F;           // bigger/smaller than (bounding-box volumes)
};

// All true facts of the room (every predicate group), deterministic order, no duplicates.
std::vector<Relationship> CandidateRelationships(const Room& room, const RelationshipParams& params,
                                                 Rng& rng);

// A subset with the 3DSSG predicate shares and 10-13 relationships per object, sorted by
// (subject, object, predicate).
std::vector<Relationship> DeriveRelationships(const Room& room, const RelationshipParams& params,
                                              Rng& rng);

}  // namespace sgalign::generator
