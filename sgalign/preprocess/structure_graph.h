// The structure graph (method.md section 2): node feature c_root - c_i, with c_i the object's
// convex-hull barycentre and root the object that appears in the most relationships; edges
// either the scene graph's relationships or the complete directed graph (the reference's
// choice). The structure encoder S (two GAT layers) runs on it.
//
// Thread-safety: pure functions.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string_view>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "sgalign/preprocess/kept_relationships.h"
#include "sgalign/preprocess/scene_features.h"

namespace sgalign {

enum class StructureEdges {
  kRelationships,  // one edge subject -> object per related pair (several predicates: one edge)
  kComplete,       // every ordered pair of distinct objects (the reference implementation)
};

std::string_view StructureEdgesName(StructureEdges mode);  // "relationships" | "complete"
std::optional<StructureEdges> ParseStructureEdges(std::string_view name);

// Row of the root object: the one in the most distinct relationship triples, as subject or
// object (a self-relationship counts once); ties go to the lowest object id. object_ids[row]
// gives each row's id; relationships must index rows < object_ids.size(). -1 when there are no
// rows. (The reference counts distinct (subject, object) pairs; with one predicate per pair,
// the common case, both agree.)
std::int32_t RootObjectRow(std::span<const RowRelationship> relationships,
                           std::span<const std::int32_t> object_ids);

// Directed edges (source row, target row), no self-loops, sorted by (source, target), no
// duplicates. kComplete ignores the relationships.
std::vector<std::array<std::int32_t, 2>> StructureGraphEdges(
    std::span<const RowRelationship> relationships, std::int32_t num_objects,
    StructureEdges mode);

// Row i = barycentres[root_row] - barycentres[i]; unchanged when the whole scene is translated.
RowPoints StructureFeatures(std::span<const Eigen::Vector3f> barycentres, std::int32_t root_row);

}  // namespace sgalign
