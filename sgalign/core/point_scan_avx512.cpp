// Compiled with -mavx512f -mfma -ffp-contract=off (sgalign/core/CMakeLists.txt); no Eigen or
// std container here (point_scan_kernel.h).
#include <immintrin.h>

#include "sgalign/core/point_scan_kernel.h"

namespace sgalign::detail {
namespace {
constexpr std::size_t kLanes = 16;  // point_scan.h's kScanLanes
}  // namespace

ScanResult ScanNearestAvx512(const float* xs, const float* ys, const float* zs, std::size_t count,
                             float x, float y, float z, float bound) {
  const __m512 qx = _mm512_set1_ps(x);
  const __m512 qy = _mm512_set1_ps(y);
  const __m512 qz = _mm512_set1_ps(z);
  __m512 best = _mm512_set1_ps(bound);
  __m512i best_index = _mm512_set1_epi32(-1);
  __m512i index = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  const __m512i step = _mm512_set1_epi32(static_cast<int>(kLanes));
  for (std::size_t i = 0; i < count; i += kLanes) {
    const __m512 dx = _mm512_sub_ps(qx, _mm512_loadu_ps(xs + i));
    const __m512 dy = _mm512_sub_ps(qy, _mm512_loadu_ps(ys + i));
    const __m512 dz = _mm512_sub_ps(qz, _mm512_loadu_ps(zs + i));
    const __m512 d2 = _mm512_add_ps(_mm512_add_ps(_mm512_mul_ps(dx, dx), _mm512_mul_ps(dy, dy)),
                                    _mm512_mul_ps(dz, dz));
    const __mmask16 closer = _mm512_cmp_ps_mask(d2, best, _CMP_LT_OQ);
    best = _mm512_mask_mov_ps(best, closer, d2);
    best_index = _mm512_mask_mov_epi32(best_index, closer, index);
    index = _mm512_add_epi32(index, step);
  }
  alignas(64) float lane_best[kLanes];
  alignas(64) std::int32_t lane_index[kLanes];
  _mm512_store_ps(lane_best, best);
  _mm512_store_si512(lane_index, best_index);
  ScanResult out;
  for (std::size_t l = 0; l < kLanes; ++l) {
    if (lane_index[l] < 0) continue;
    if (out.index < 0 || lane_best[l] < out.squared_distance ||
        (lane_best[l] == out.squared_distance && lane_index[l] < out.index)) {
      out.index = lane_index[l];
      out.squared_distance = lane_best[l];
    }
  }
  return out;
}

}  // namespace sgalign::detail
