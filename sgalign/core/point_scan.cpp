#include "sgalign/core/point_scan.h"

namespace sgalign::detail {

bool CanScan() {
  static const bool supported = __builtin_cpu_supports("avx512f");
  return supported;
}

}  // namespace sgalign::detail
