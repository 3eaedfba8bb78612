#include "sgalign/preprocess/fps_kernel.h"

#include <cstring>

namespace sgalign::detail {
namespace {

// One block of 16 lanes (GCC/Clang vector extensions: one AVX-512 register, two AVX2 registers,
// four SSE registers, whichever the clone targets). The running per-lane maximum and its index
// stay in registers for the whole pass.
constexpr std::int32_t kLanes = 16;
using Floats = float __attribute__((vector_size(kLanes * sizeof(float))));
using Ints = std::int32_t __attribute__((vector_size(kLanes * sizeof(std::int32_t))));

}  // namespace

// One clone per instruction set; the dynamic loader picks the best the CPU supports. The file
// is compiled with -ffp-contract=off: every clone rounds the same way, so they agree exactly.
__attribute__((target_clones("avx512f", "avx2", "default")))
std::int32_t UpdateDistancesAndFindFarthest(const FpsCloud& cloud, std::int32_t chosen,
                                            float* dist) {
  const float* x = cloud.x;
  const float* y = cloud.y;
  const float* z = cloud.z;
  const std::int32_t n = cloud.n;
  const float px = x[chosen];
  const float py = y[chosen];
  const float pz = z[chosen];

  // Chosen points hold a negative dist that no squared distance undercuts and that never wins.
  Floats best = Floats{} - 1.0F;
  Ints best_index = Ints{} - 1;
  Ints index;
  for (std::int32_t l = 0; l < kLanes; ++l) index[l] = l;

  std::int32_t i = 0;
  for (; i + kLanes <= n; i += kLanes) {
    // memcpy: unaligned loads and stores without aliasing casts (compiled to vmovups).
    Floats vx;
    Floats vy;
    Floats vz;
    Floats cur;
    std::memcpy(&vx, x + i, sizeof(vx));
    std::memcpy(&vy, y + i, sizeof(vy));
    std::memcpy(&vz, z + i, sizeof(vz));
    std::memcpy(&cur, dist + i, sizeof(cur));
    const Floats dx = vx - px;
    const Floats dy = vy - py;
    const Floats dz = vz - pz;
    const Floats dd = dx * dx + dy * dy + dz * dz;
    const Floats nd = dd < cur ? dd : cur;
    std::memcpy(dist + i, &nd, sizeof(nd));
    const Ints farther = nd > best;  // all bits set where true
    best = farther ? nd : best;
    best_index = farther ? index : best_index;
    index += kLanes;
  }

  // Each lane holds its first maximum; across lanes, the larger value wins and then the lower
  // index, which gives the first maximum overall.
  float max_value = -1.0F;
  std::int32_t max_index = -1;
  for (std::int32_t l = 0; l < kLanes; ++l) {
    if (best_index[l] < 0) continue;
    if (best[l] > max_value || (best[l] == max_value && best_index[l] < max_index)) {
      max_value = best[l];
      max_index = best_index[l];
    }
  }
  // The tail has the highest indices: it wins only when strictly farther.
  for (; i < n; ++i) {
    const float dx = x[i] - px;
    const float dy = y[i] - py;
    const float dz = z[i] - pz;
    const float dd = dx * dx + dy * dy + dz * dz;
    const float nd = dd < dist[i] ? dd : dist[i];
    dist[i] = nd;
    if (nd > max_value) {
      max_value = nd;
      max_index = i;
    }
  }
  return max_index;
}

}  // namespace sgalign::detail
