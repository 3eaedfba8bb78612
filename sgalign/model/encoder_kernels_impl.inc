// Body of the object encoder's kernels, included once by each instruction-set variant
// (encoder_kernels_{baseline,avx2,avx512}.cpp), which first defines
//   SGALIGN_KERNEL_NAMESPACE  the variant's namespace (baseline, avx2, avx512), and
//   Eigen                     a variant-private name for Eigen's namespace,
// so that nothing inline is shared between code compiled with different -m flags (see
// encoder_kernels.h). No other project header with Eigen in it may be included here.
#ifndef SGALIGN_KERNEL_NAMESPACE
#error "define SGALIGN_KERNEL_NAMESPACE before including encoder_kernels_impl.inc"
#endif

// Eigen's GEMM packs its operands into buffers it allocates per call, on the heap above this
// size. The encoder's largest are 128 KiB each (256 rows x depth 128, depth 128 x 256 columns),
// the other Linear layers' of the same order: with this limit they live on the stack and Embed()
// does no heap allocation (tests/model/allocation_test.cpp). The setting is private to this
// translation unit's renamed copy of Eigen.
#define EIGEN_STACK_ALLOCATION_LIMIT (1024 * 1024)
#define EIGEN_DONT_PARALLELIZE

#include <algorithm>
#include <limits>

#include <Eigen/Core>

#include "sgalign/model/encoder_kernels.h"

namespace sgalign::model::kernels::SGALIGN_KERNEL_NAMESPACE {
namespace {

using RowMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using ConstRowMap = Eigen::Map<const RowMatrix>;
using RowMap = Eigen::Map<RowMatrix>;

// out (rows x 64) = ReLU((x - origin) W0^T + b0), the K = 3 first layer as three broadcast-FMAs
// over the 64 output channels.
void FirstLayer(const float* __restrict x, int rows, const float* __restrict origin,
                const float* __restrict w0_t, const float* __restrict b0, float* __restrict out) {
  const float* __restrict wx = w0_t;
  const float* __restrict wy = w0_t + kHidden0;
  const float* __restrict wz = w0_t + 2 * kHidden0;
  for (int r = 0; r < rows; ++r) {
    const float px = x[3 * r] - origin[0];
    const float py = x[3 * r + 1] - origin[1];
    const float pz = x[3 * r + 2] - origin[2];
    float* __restrict o = out + static_cast<std::ptrdiff_t>(r) * kHidden0;
    for (int c = 0; c < kHidden0; ++c) {
      const float v = b0[c] + wx[c] * px + wy[c] * py + wz[c] * pz;
      o[c] = v > 0.0F ? v : 0.0F;
    }
  }
}

// a (rows x cols) = ReLU(a + bias), one pass over a block that is still in cache.
void AddBiasRelu(float* __restrict a, int rows, int cols, const float* __restrict bias) {
  for (int r = 0; r < rows; ++r) {
    float* __restrict row = a + static_cast<std::ptrdiff_t>(r) * cols;
    for (int c = 0; c < cols; ++c) {
      const float v = row[c] + bias[c];
      row[c] = v > 0.0F ? v : 0.0F;
    }
  }
}

// running_max[c] = max(running_max[c], max_r a[r, c]): the max-pool over points, fused right
// after the last layer's GEMM while its block is in cache.
void ColumnMax(const float* __restrict a, int rows, int cols, float* __restrict running_max) {
  for (int r = 0; r < rows; ++r) {
    const float* __restrict row = a + static_cast<std::ptrdiff_t>(r) * cols;
    for (int c = 0; c < cols; ++c) running_max[c] = std::max(running_max[c], row[c]);
  }
}

// c (m x n) = a (m x k) * b^T with b (n x k), all row-major.
void GemmAbt(const float* a, const float* b, float* c, int m, int k, int n) {
  RowMap(c, m, n).noalias() = ConstRowMap(a, m, k) * ConstRowMap(b, n, k).transpose();
}

void PoolObjectFeatures(const PointMlpView& mlp, const float* points, int num_objects,
                        int num_points, const float* origin, float* pooled, float* scratch) {
  const int block = std::min(num_points, kPointBlockRows);
  float* a0 = scratch;                                             // block x 64
  float* a1 = a0 + static_cast<std::ptrdiff_t>(block) * kHidden0;  // block x 128
  float* a2 = a1 + static_cast<std::ptrdiff_t>(block) * kHidden1;  // block x 256
  for (int o = 0; o < num_objects; ++o) {
    float* pool = pooled + static_cast<std::ptrdiff_t>(o) * kHidden2;
    std::fill(pool, pool + kHidden2, -std::numeric_limits<float>::infinity());
    const float* object_points = points + static_cast<std::ptrdiff_t>(o) * num_points * kPointDims;
    for (int start = 0; start < num_points; start += block) {
      const int rows = std::min(block, num_points - start);
      FirstLayer(object_points + static_cast<std::ptrdiff_t>(start) * kPointDims, rows, origin,
                 mlp.w0_t, mlp.b0, a0);
      GemmAbt(a0, mlp.w1, a1, rows, kHidden0, kHidden1);
      AddBiasRelu(a1, rows, kHidden1, mlp.b1);
      GemmAbt(a1, mlp.w2, a2, rows, kHidden1, kHidden2);
      ColumnMax(a2, rows, kHidden2, pool);
    }
    // max_p ReLU(y_p + b) = ReLU(max_p y_p + b): bias and ReLU once per object, not per point.
    for (int c = 0; c < kHidden2; ++c) {
      const float v = pool[c] + mlp.b2[c];
      pool[c] = v > 0.0F ? v : 0.0F;
    }
  }
}

}  // namespace

// The variant's table, picked up by encoder_kernels.cpp.
extern const EncoderKernels kKernels;
const EncoderKernels kKernels{SGALIGN_KERNEL_ISA, Precision::kFp32, &PoolObjectFeatures, &GemmAbt};

}  // namespace sgalign::model::kernels::SGALIGN_KERNEL_NAMESPACE
