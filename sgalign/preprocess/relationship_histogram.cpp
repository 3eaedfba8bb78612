#include "sgalign/preprocess/relationship_histogram.h"

#include <set>
#include <utility>
#include <vector>

#include "sgalign/core/predicates.h"

namespace sgalign {

std::string_view HistogramDirectionName(HistogramDirection d) {
  switch (d) {
    case HistogramDirection::kOutgoing: return "outgoing";
    case HistogramDirection::kIncoming: return "incoming";
    case HistogramDirection::kBoth: return "both";
  }
  return "unknown";
}

std::optional<HistogramDirection> ParseHistogramDirection(std::string_view name) {
  if (name == "outgoing") return HistogramDirection::kOutgoing;
  if (name == "incoming") return HistogramDirection::kIncoming;
  if (name == "both") return HistogramDirection::kBoth;
  return std::nullopt;
}

RowMatrixXf RelationshipHistogram(std::span<const RowRelationship> relationships,
                                  std::int32_t num_objects, const HistogramOptions& options) {
  RowMatrixXf histogram = RowMatrixXf::Zero(num_objects, kNumPredicates);
  const bool outgoing = options.direction != HistogramDirection::kIncoming;
  const bool incoming = options.direction != HistogramDirection::kOutgoing;
  for (const RowRelationship& r : relationships) {
    if (outgoing) histogram(r.subject, r.predicate) += 1.0F;
    if (incoming) histogram(r.object, r.predicate) += 1.0F;
  }
  if (options.count_unrelated_as_none && num_objects > 1) {
    // Distinct partners of each row per counted direction (relationships are sorted by subject
    // but not by object, hence the sets).
    std::set<std::pair<std::int32_t, std::int32_t>> out_pairs;
    std::set<std::pair<std::int32_t, std::int32_t>> in_pairs;
    for (const RowRelationship& r : relationships) {
      if (r.subject == r.object) continue;
      if (outgoing) out_pairs.emplace(r.subject, r.object);
      if (incoming) in_pairs.emplace(r.object, r.subject);
    }
    std::vector<std::int32_t> unrelated(static_cast<std::size_t>(num_objects), 0);
    const std::int32_t others = num_objects - 1;
    for (std::int32_t row = 0; row < num_objects; ++row) {
      unrelated[static_cast<std::size_t>(row)] = (outgoing ? others : 0) + (incoming ? others : 0);
    }
    for (const auto& pair : out_pairs) --unrelated[static_cast<std::size_t>(pair.first)];
    for (const auto& pair : in_pairs) --unrelated[static_cast<std::size_t>(pair.first)];
    for (std::int32_t row = 0; row < num_objects; ++row) {
      histogram(row, 0) += static_cast<float>(unrelated[static_cast<std::size_t>(row)]);
    }
  }
  return histogram;
}

}  // namespace sgalign
