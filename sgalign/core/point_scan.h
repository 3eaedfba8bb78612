// The nearest of a few hundred points by a plain scan, 16 at a time with AVX-512: several times
// faster than a kd-tree's descent at that size (PointKdTree uses it for its small trees).
//
// The squared distance is summed as nanoflann's L2 metric sums it, (dx^2 + dy^2) + dz^2 with
// each product rounded (this file's kernel is compiled without contraction into FMA), so a
// scan and the tree give the same value to the bit. Internal to sgalign_core.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "sgalign/core/point_scan_kernel.h"

namespace sgalign::detail {

inline constexpr std::size_t kScanLanes = 16;
// A padding point's coordinates: no query of a scene prefers it, and its square stays finite.
inline constexpr float kScanFar = 1e18F;

// Points as three coordinate arrays, padded to a multiple of 16 with far-away points that no
// query within range can prefer.
struct PointColumns {
  std::vector<float> x, y, z;
  std::size_t size = 0;  // the real points
};

// Whether this CPU runs ScanNearest (AVX-512F).
bool CanScan();

// The index and squared distance of the closest point strictly nearer than `bound` (squared);
// index -1 when none is. Lowest index among equals. Requires CanScan().
inline ScanResult ScanNearest(const PointColumns& c, float x, float y, float z, float bound) {
  return ScanNearestAvx512(c.x.data(), c.y.data(), c.z.data(), c.x.size(), x, y, z, bound);
}

}  // namespace sgalign::detail
