#include "sgalign/preprocess/structure_graph.h"

#include <algorithm>

namespace sgalign {

std::string_view StructureEdgesName(StructureEdges mode) {
  switch (mode) {
    case StructureEdges::kRelationships: return "relationships";
    case StructureEdges::kComplete: return "complete";
  }
  return "unknown";
}

std::optional<StructureEdges> ParseStructureEdges(std::string_view name) {
  if (name == "relationships") return StructureEdges::kRelationships;
  if (name == "complete") return StructureEdges::kComplete;
  return std::nullopt;
}

std::int32_t RootObjectRow(std::span<const RowRelationship> relationships,
                           std::span<const std::int32_t> object_ids) {
  if (object_ids.empty()) return -1;
  std::vector<std::int64_t> degree(object_ids.size(), 0);
  for (const RowRelationship& r : relationships) {
    ++degree[static_cast<std::size_t>(r.subject)];
    if (r.object != r.subject) ++degree[static_cast<std::size_t>(r.object)];
  }
  std::size_t root = 0;
  for (std::size_t row = 1; row < object_ids.size(); ++row) {
    if (degree[row] > degree[root] ||
        (degree[row] == degree[root] && object_ids[row] < object_ids[root])) {
      root = row;
    }
  }
  return static_cast<std::int32_t>(root);
}

std::vector<std::array<std::int32_t, 2>> StructureGraphEdges(
    std::span<const RowRelationship> relationships, std::int32_t num_objects,
    StructureEdges mode) {
  std::vector<std::array<std::int32_t, 2>> edges;
  if (mode == StructureEdges::kComplete) {
    if (num_objects > 1) {
      edges.reserve(static_cast<std::size_t>(num_objects) *
                    static_cast<std::size_t>(num_objects - 1));
    }
    for (std::int32_t s = 0; s < num_objects; ++s) {
      for (std::int32_t t = 0; t < num_objects; ++t) {
        if (s != t) edges.push_back({s, t});
      }
    }
    return edges;
  }
  edges.reserve(relationships.size());
  for (const RowRelationship& r : relationships) {
    if (r.subject != r.object) edges.push_back({r.subject, r.object});
  }
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  return edges;
}

RowPoints StructureFeatures(std::span<const Eigen::Vector3f> barycentres, std::int32_t root_row) {
  RowPoints features(static_cast<Eigen::Index>(barycentres.size()), 3);
  if (barycentres.empty()) return features;
  const Eigen::Vector3f root = barycentres[static_cast<std::size_t>(root_row)];
  for (std::size_t i = 0; i < barycentres.size(); ++i) {
    features.row(static_cast<Eigen::Index>(i)) = (root - barycentres[i]).transpose();
  }
  return features;
}

}  // namespace sgalign
