// The 41-d relationship feature (method.md section 2): per object, a histogram of the
// predicates of its relationships, indexed by the 3DSSG list (predicates.h). Each distinct
// (subject, object, predicate) triple counts once at its own predicate's index, so an object
// pair with several predicates adds one count at each of them (the reference implementation
// mis-assigns predicates in that case; see docs/preprocessing.md).
//
// Thread-safety: pure function.
#pragma once

#include <optional>
#include <span>
#include <string_view>

#include "sgalign/preprocess/kept_relationships.h"
#include "sgalign/preprocess/scene_features.h"

namespace sgalign {

enum class HistogramDirection {
  kOutgoing,  // a triple counts for its subject (the reference)
  kIncoming,  // ... for its object
  kBoth,      // ... for both (a self-relationship then counts twice)
};

std::string_view HistogramDirectionName(HistogramDirection d);  // outgoing | incoming | both
std::optional<HistogramDirection> ParseHistogramDirection(std::string_view name);

struct HistogramOptions {
  HistogramDirection direction = HistogramDirection::kOutgoing;
  // The reference implementation adds a "none" triple for every ordered pair of distinct objects
  // without a relationship and counts those too: each object then also gets, at index 0, the
  // number of other objects it has no relationship with (in the counted direction). Off by
  // default; on to reproduce features of the reference's checkpoints.
  bool count_unrelated_as_none = false;
};

// num_objects x 41 counts (floats). Relationships must index rows < num_objects.
RowMatrixXf RelationshipHistogram(std::span<const RowRelationship> relationships,
                                  std::int32_t num_objects, const HistogramOptions& options = {});

}  // namespace sgalign
