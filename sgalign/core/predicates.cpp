#include "sgalign/core/predicates.h"

namespace sgalign {

std::optional<int> PredicateIndex(std::string_view name) {
  for (int i = 0; i < kNumPredicates; ++i) {
    if (kPredicates[static_cast<std::size_t>(i)] == name) return i;
  }
  return std::nullopt;
}

}  // namespace sgalign
