// The AVX-512 kernel of point_scan.h, over raw coordinate arrays: its file is compiled for
// AVX-512 and includes nothing but this (no Eigen, no std containers), so that no inline
// function compiled there can be linked into baseline code.
#pragma once

#include <cstddef>
#include <cstdint>

namespace sgalign::detail {

struct ScanResult {
  std::int32_t index = -1;  // -1: no point strictly nearer than the bound
  float squared_distance = 0.F;
};

// `count` a multiple of 16. Lowest index among equal distances.
ScanResult ScanNearestAvx512(const float* xs, const float* ys, const float* zs, std::size_t count,
                             float x, float y, float z, float bound);

}  // namespace sgalign::detail
