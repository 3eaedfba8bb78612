// The object encoder's hot kernels (method.md section 3, "Object encoder P"), compiled once per
// instruction set and chosen at run time from the CPU's features.
//
// Why this header has no Eigen in it: every variant (baseline x86-64, AVX2+FMA, AVX-512) is its
// own translation unit compiled with its own -m flags. If those translation units shared inline
// Eigen template instantiations, the linker would keep one copy of each (they have the same
// mangled name) and a baseline caller could end up in AVX-512 code. So each variant TU renames
// Eigen's namespace before including it (encoder_kernels_impl.inc) and puts its own functions in
// its own namespace; the only things crossing the boundary are the plain pointers and integers
// declared here. tests/model/check_kernel_symbols.sh checks the object files for this.
//
// Thread-safety: the kernels are pure functions of their arguments; distinct scratch buffers may
// be used from distinct threads at the same time.
#pragma once

#include <cstddef>
#include <string_view>

namespace sgalign::model::kernels {

// Widths of the PointNet's shared per-point MLP 3 -> 64 -> 128 -> 256.
inline constexpr int kPointDims = 3;
inline constexpr int kHidden0 = 64;
inline constexpr int kHidden1 = 128;
inline constexpr int kHidden2 = 256;

// Points of one object processed together: keeps the block's activations (256 x 448 floats,
// 448 KiB) in the per-core L2 cache, and the max-pool runs on them right after the last layer.
// Measured: 128 and 512 rows within 3% of 256; 32 rows 20% slower (docs/model-speed.md).
inline constexpr int kPointBlockRows = 256;

// Borrowed views of the per-point MLP weights, PyTorch layout [out, in] row-major, except w0_t,
// the first layer transposed to [3, 64] (the K = 3 layer runs as three broadcast-FMAs).
struct PointMlpView {
  const float* w0_t = nullptr;  // [3, 64]
  const float* b0 = nullptr;    // [64]
  const float* w1 = nullptr;    // [128, 64]
  const float* b1 = nullptr;    // [128]
  const float* w2 = nullptr;    // [256, 128]
  const float* b2 = nullptr;    // [256]
};

// Floats of scratch that PoolObjectFeatures needs for objects of num_points points.
std::size_t PointMlpScratchFloats(int num_points);

enum class InstructionSet { kBaseline = 0, kAvx2 = 1, kAvx512 = 2 };

std::string_view InstructionSetName(InstructionSet isa);  // "baseline", "avx2", "avx512"

// One compiled variant of the kernels.
struct EncoderKernels {
  InstructionSet isa;
  // pooled[o, :] = max over the points p of object o of
  //   ReLU(W2 ReLU(W1 ReLU(W0 (x_p - origin) + b0) + b1) + b2)          (256 floats per object)
  // points: (num_objects * num_points) x 3 row-major; origin: 3 floats; pooled: num_objects x 256;
  // scratch: PointMlpScratchFloats(num_points) floats, 64-byte aligned. Requires num_points >= 1.
  void (*pool_object_features)(const PointMlpView& mlp, const float* points, int num_objects,
                               int num_points, const float* origin, float* pooled, float* scratch);
  // c (m x n, row-major) = a (m x k, row-major) * b^T, b given as (n x k, row-major): the
  // shape of every Linear layer. Used by the benchmark to measure this variant's GEMM peak.
  void (*gemm_abt)(const float* a, const float* b, float* c, int m, int k, int n);
};

// Whether this CPU (and its operating system) can run the variant.
bool CpuSupports(InstructionSet isa);
// The best variant this CPU supports.
InstructionSet BestInstructionSet();
// The compiled variant; the caller checks CpuSupports() first.
const EncoderKernels& KernelsFor(InstructionSet isa);

}  // namespace sgalign::model::kernels
