#include "sgalign/preprocess/fps_kernel.h"

namespace sgalign::detail {
namespace {

// Lanes of the running argmax: wide enough for one AVX-512 register of floats, so the compiler
// keeps `best` and `best_index` in vector registers and vectorises the whole block.
constexpr std::int32_t kLanes = 16;

}  // namespace

// One clone per instruction set; the dynamic loader picks the best the CPU supports. The file
// is compiled with -ffp-contract=off: every clone rounds the same way, so they agree exactly.
__attribute__((target_clones("avx512f", "avx2", "default")))
std::int32_t UpdateDistancesAndFindFarthest(const FpsCloud& cloud, std::int32_t chosen,
                                            float* dist) {
  const float* __restrict x = cloud.x;
  const float* __restrict y = cloud.y;
  const float* __restrict z = cloud.z;
  float* __restrict d = dist;
  const std::int32_t n = cloud.n;
  const float px = x[chosen];
  const float py = y[chosen];
  const float pz = z[chosen];

  float best[kLanes];
  std::int32_t best_index[kLanes];
  for (std::int32_t l = 0; l < kLanes; ++l) {
    best[l] = -1.0F;
    best_index[l] = -1;
  }

  std::int32_t i = 0;
  for (; i + kLanes <= n; i += kLanes) {
    for (std::int32_t l = 0; l < kLanes; ++l) {
      const float dx = x[i + l] - px;
      const float dy = y[i + l] - py;
      const float dz = z[i + l] - pz;
      const float dd = dx * dx + dy * dy + dz * dz;
      const float cur = d[i + l];
      // Chosen points hold a negative value that no squared distance undercuts.
      const float nd = dd < cur ? dd : cur;
      d[i + l] = nd;
      const bool farther = nd > best[l];
      best[l] = farther ? nd : best[l];
      best_index[l] = farther ? i + l : best_index[l];
    }
  }
  float tail_best = -1.0F;
  std::int32_t tail_index = -1;
  for (; i < n; ++i) {
    const float dx = x[i] - px;
    const float dy = y[i] - py;
    const float dz = z[i] - pz;
    const float dd = dx * dx + dy * dy + dz * dz;
    const float nd = dd < d[i] ? dd : d[i];
    d[i] = nd;
    if (nd > tail_best) {
      tail_best = nd;
      tail_index = i;
    }
  }

  // Each lane holds its first maximum; across lanes, the larger value wins and then the lower
  // index, which is the first maximum overall (the tail has the highest indices).
  float max_value = -1.0F;
  std::int32_t max_index = -1;
  for (std::int32_t l = 0; l < kLanes; ++l) {
    if (best_index[l] < 0) continue;
    if (best[l] > max_value || (best[l] == max_value && best_index[l] < max_index)) {
      max_value = best[l];
      max_index = best_index[l];
    }
  }
  if (tail_index >= 0 && tail_best > max_value) max_index = tail_index;
  return max_index;
}

}  // namespace sgalign::detail
