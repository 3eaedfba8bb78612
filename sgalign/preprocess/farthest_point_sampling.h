// Farthest point sampling (FPS) of an object's points, method.md section 2: "farthest point
// sampling to 512 points (random start; sample with replacement when an object has fewer than
// 512 points)".
//
// Algorithm: greedy FPS. The first sample is a uniformly random point (drawn from `seed` with
// SplitMix64, so the result is a pure function of points, num_samples and seed); every further
// sample is the point whose squared distance to the nearest chosen sample is largest, ties going
// to the lowest index. Cost O(num_samples * n) time and O(n) extra memory, one pass over a
// contiguous float distance array per sample (vectorised; AVX2 / AVX-512 variants are chosen at
// run time and give bit-identical results because no fused multiply-add is used).
//
// With replacement when n < num_samples: FPS orders ALL n points first (so every point appears
// at least once), then num_samples - n indices are drawn uniformly with replacement from
// [0, n). (The reference implementation draws all num_samples uniformly with replacement and
// may miss points; covering every point keeps the whole object's shape.)
//
// Thread-safety: pure function, no shared state.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "sgalign/core/status.h"

namespace sgalign {

inline constexpr int kDefaultSampledPoints = 512;

// Returns num_samples indices into `points`:
// - n >= num_samples: num_samples distinct indices in FPS order;
// - 0 < n < num_samples: a permutation of [0, n) in FPS order, followed by random repeats.
// Coordinates must be finite (validated scene graphs are); with non-finite coordinates the
// indices are still valid and distinct, but their order is unspecified.
// INVALID_ARGUMENT when points is empty, num_samples < 1, or n does not fit in int32.
StatusOr<std::vector<std::int32_t>> FarthestPointSample(std::span<const Eigen::Vector3f> points,
                                                        int num_samples, std::uint64_t seed);

}  // namespace sgalign
