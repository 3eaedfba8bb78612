// The relationships of a pre-processed scene graph, in terms of feature rows: only those whose
// subject and object are both kept objects (objects dropped for having too few points take
// their relationships with them), each distinct (subject, object, predicate) triple once.
// Everything downstream (histogram, root, structure edges) reads this one list.
//
// Thread-safety: pure functions.
#pragma once

#include <compare>
#include <cstdint>
#include <span>
#include <unordered_map>
#include <vector>

#include "sgalign/core/scene_graph.h"
#include "sgalign/core/status.h"

namespace sgalign {

// subject --predicate--> object, both as rows of the scene's feature matrices.
struct RowRelationship {
  std::int32_t subject = 0;
  std::int32_t object = 0;
  std::int32_t predicate = 0;

  friend auto operator<=>(const RowRelationship&, const RowRelationship&) = default;
};

struct KeptRelationshipCounts {
  std::size_t kept = 0;
  std::size_t duplicates = 0;     // a triple seen again
  std::size_t dropped_ends = 0;   // subject or object not a kept object
};

// Maps each relationship's ids through row_of_id; sorted by (subject, object, predicate),
// duplicates removed. INVALID_ARGUMENT for a predicate outside 0..40, or an id that is neither a
// kept object nor in `dropped_ids` (a relationship naming an object the scene does not have).
StatusOr<std::vector<RowRelationship>> KeptRelationships(
    std::span<const Relationship> relationships,
    const std::unordered_map<std::int32_t, std::int32_t>& row_of_id,
    std::span<const std::int32_t> dropped_ids, KeptRelationshipCounts* counts = nullptr);

}  // namespace sgalign
