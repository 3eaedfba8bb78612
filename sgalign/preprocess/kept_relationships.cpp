#include "sgalign/preprocess/kept_relationships.h"

#include <algorithm>
#include <initializer_list>

#include "sgalign/core/predicates.h"

namespace sgalign {

StatusOr<std::vector<RowRelationship>> KeptRelationships(
    std::span<const Relationship> relationships,
    const std::unordered_map<std::int32_t, std::int32_t>& row_of_id,
    std::span<const std::int32_t> dropped_ids, KeptRelationshipCounts* counts) {
  std::vector<std::int32_t> dropped(dropped_ids.begin(), dropped_ids.end());
  std::sort(dropped.begin(), dropped.end());
  auto is_known = [&](std::int32_t id) {
    return row_of_id.contains(id) || std::binary_search(dropped.begin(), dropped.end(), id);
  };
  KeptRelationshipCounts c;
  std::vector<RowRelationship> rows;
  rows.reserve(relationships.size());
  for (std::size_t i = 0; i < relationships.size(); ++i) {
    const Relationship& r = relationships[i];
    if (!IsValidPredicate(r.predicate)) {
      return InvalidArgument("relationship {} ({} -> {}): unknown predicate index {}", i,
                             r.subject_id, r.object_id, r.predicate);
    }
    for (const std::int32_t id : {r.subject_id, r.object_id}) {
      if (!is_known(id)) {
        return InvalidArgument("relationship {} ({} -> {}): object {} is not in the scene", i,
                               r.subject_id, r.object_id, id);
      }
    }
    const auto s = row_of_id.find(r.subject_id);
    const auto o = row_of_id.find(r.object_id);
    if (s == row_of_id.end() || o == row_of_id.end()) {
      ++c.dropped_ends;
      continue;
    }
    rows.push_back({s->second, o->second, r.predicate});
  }
  std::sort(rows.begin(), rows.end());
  const auto last = std::unique(rows.begin(), rows.end());
  c.duplicates = static_cast<std::size_t>(rows.end() - last);
  rows.erase(last, rows.end());
  c.kept = rows.size();
  if (counts != nullptr) *counts = c;
  return rows;
}

}  // namespace sgalign
