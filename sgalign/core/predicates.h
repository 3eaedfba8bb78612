// The 3DSSG relationship vocabulary: 41 predicates, "none" at index 0. The index of a predicate
// in this list is the index used by relationships.json, by the 41-d relationship histogram and
// by the model. The list is a fact of the 3DSSG data set and is pinned by a test against the
// reference file.
#pragma once

#include <array>
#include <optional>
#include <string_view>

namespace sgalign {

inline constexpr int kNumPredicates = 41;

inline constexpr std::array<std::string_view, kNumPredicates> kPredicates = {
    "none",
    "supported by",
    "left",
    "right",
    "front",
    "behind",
    "close by",
    "inside",
    "bigger than",
    "smaller than",
    "higher than",
    "lower than",
    "same symmetry as",
    "same as",
    "attached to",
    "standing on",
    "lying on",
    "hanging on",
    "connected to",
    "leaning against",
    "part of",
    "belonging to",
    "build in",
    "standing in",
    "cover",
    "lying in",
    "hanging in",
    "same color",
    "same material",
    "same texture",
    "same shape",
    "same state",
    "same object type",
    "messier than",
    "cleaner than",
    "fuller than",
    "more closed",
    "more open",
    "brighter than",
    "darker than",
    "more comfortable than"};

// Index of a predicate name (exact match), or nullopt.
std::optional<int> PredicateIndex(std::string_view name);

inline bool IsValidPredicate(int index) { return index >= 0 && index < kNumPredicates; }

}  // namespace sgalign
