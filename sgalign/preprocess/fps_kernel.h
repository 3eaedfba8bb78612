// The hot loop of farthest point sampling, in its own translation unit (compiled with -O3 and
// run-time dispatched CPU variants). Internal to the preprocess module.
#pragma once

#include <cstdint>

namespace sgalign::detail {

// Coordinates as three contiguous arrays (structure of arrays) of n points.
struct FpsCloud {
  const float* x;
  const float* y;
  const float* z;
  std::int32_t n;
};

// dist[i] is point i's squared distance to the nearest chosen sample, or a negative value when
// point i is itself chosen. Lowers every unchosen dist[i] to its squared distance to point
// `chosen`, and returns the unchosen index with the largest dist (lowest index on ties), or -1
// when no entry is a non-negative number.
std::int32_t UpdateDistancesAndFindFarthest(const FpsCloud& cloud, std::int32_t chosen,
                                            float* dist);

}  // namespace sgalign::detail
