// The object encoder's hot kernels (method.md section 3, "Object encoder P"), compiled once per
// instruction set and chosen at run time from the CPU's features. Besides the FP32 variants there
// is one BF16 object encoder (AVX512-BF16, encoder_kernels_avx512bf16.cpp): bf16 operands with
// FP32 accumulation in the two large layers, chosen by the model's Precision, never by default.
//
// Why this header has no Eigen in it: every variant (baseline x86-64, AVX2+FMA, AVX-512, and
// the BF16 encoder) is its own translation unit compiled with its own -m flags. If those
// translation units shared inline Eigen template instantiations, the linker would keep one copy
// of each (they have the same mangled name) and a baseline caller could end up in AVX-512 code.
// So each variant TU renames Eigen's namespace before including it (encoder_kernels_impl.inc)
// and puts its own functions in its own namespace; the only things crossing the boundary are
// the plain pointers and integers declared here. tests/model/check_kernel_symbols.sh checks the
// object files for this.
//
// Thread-safety: the kernels are pure functions of their arguments; distinct scratch buffers may
// be used from distinct threads at the same time.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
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
// the first layer transposed to [3, 64] (the K = 3 layer runs as three broadcast-FMAs), and the
// bf16 copies of layers 1 and 2 that only the BF16 encoder reads (PackBf16Weights; null where
// the model runs in FP32).
struct PointMlpView {
  const float* w0_t = nullptr;             // [3, 64]
  const float* b0 = nullptr;               // [64]
  const float* w1 = nullptr;               // [128, 64]
  const float* b1 = nullptr;               // [128]
  const float* w2 = nullptr;               // [256, 128]
  const float* b2 = nullptr;               // [256]
  const std::uint16_t* w1_bf16 = nullptr;  // w1 packed, Bf16PackedElements(128, 64)
  const std::uint16_t* w2_bf16 = nullptr;  // w2 packed, Bf16PackedElements(256, 128)
};

// Floats of scratch that PoolObjectFeatures needs for objects of num_points points, in either
// precision (the FP32 encoder's block of activations is the larger: 448 floats a point, against
// 96 for the bf16 one).
std::size_t PointMlpScratchFloats(int num_points);

// The BF16 encoder's weight layout. _mm512_dpbf16_ps multiplies 16 pairs of bf16 by 16 pairs and
// adds each pair's two products to one FP32 lane, so a weight vector holds, for 16 output
// columns j, the pair (w[j, 2p], w[j, 2p + 1]) of one input pair p. The vectors are ordered
// panel by panel (kBf16PanelColumns output columns, the four accumulator columns of the
// register block), then by input pair, then by the panel's four groups of 16 columns, so that the
// kernel reads one panel's weights as one contiguous stream:
//   packed[((panel * (in / 2) + p) * 4 + g) * 32 + 2 j + e]
//       = bf16(w[panel * 64 + 16 g + j, 2 p + e])
inline constexpr int kBf16PanelColumns = 64;
// Elements of the packed copy of an [out, in] weight; out a multiple of kBf16PanelColumns, in
// even.
constexpr std::size_t Bf16PackedElements(int out, int in) {
  return static_cast<std::size_t>(out) * static_cast<std::size_t>(in);
}
// packed (Bf16PackedElements(out, in) elements, the layout above) = w ([out, in] row-major)
// rounded to bf16, to nearest, ties to even, as the kernel's own conversions of activations
// (which also flush subnormals to zero; trained weights have none).
void PackBf16Weights(const float* w, int out, int in, std::uint16_t* packed);
// f rounded to the nearest bf16 (ties to even; NaN stays NaN), as its 16 bits.
std::uint16_t FloatToBf16(float f);
float Bf16ToFloat(std::uint16_t b);

enum class InstructionSet { kBaseline = 0, kAvx2 = 1, kAvx512 = 2 };

std::string_view InstructionSetName(InstructionSet isa);  // "baseline", "avx2", "avx512"

// Arithmetic of the object encoder's per-point MLP. kFp32: FP32 throughout (every instruction
// set). kBf16: the first layer (K = 3) in FP32; the inputs of the second and third layers (the
// ReLU outputs before them) and those two layers' weights rounded to bf16, their products summed
// in FP32; biases, ReLU and the max-pool in FP32. Needs AVX512-BF16 and runs on the AVX-512
// kernels, which compute every other layer of the model in FP32.
enum class Precision { kFp32 = 0, kBf16 = 1 };

std::string_view PrecisionName(Precision precision);  // "fp32", "bf16"
// The Precision of a PrecisionName; nullopt for any other text. Inline: flag parsers of builds
// without the model library (a front end only) use it.
inline std::optional<Precision> PrecisionFromName(std::string_view name) {
  if (name == "fp32") return Precision::kFp32;
  if (name == "bf16") return Precision::kBf16;
  return std::nullopt;
}

// One compiled variant of the kernels.
struct EncoderKernels {
  InstructionSet isa;
  Precision precision;  // of pool_object_features; gemm_abt is always FP32
  // pooled[o, :] = max over the points p of object o of
  //   ReLU(W2 ReLU(W1 ReLU(W0 (x_p - origin) + b0) + b1) + b2)          (256 floats per object)
  // points: (num_objects * num_points) x 3 row-major; origin: 3 floats; pooled: num_objects x 256;
  // scratch: PointMlpScratchFloats(num_points) floats, 64-byte aligned. Requires num_points >= 1;
  // kBf16 also requires mlp.w1_bf16 and mlp.w2_bf16.
  void (*pool_object_features)(const PointMlpView& mlp, const float* points, int num_objects,
                               int num_points, const float* origin, float* pooled, float* scratch);
  // c (m x n, row-major) = a (m x k, row-major) * b^T, b given as (n x k, row-major): the
  // shape of every Linear layer. Used by the benchmark to measure this variant's GEMM peak.
  void (*gemm_abt)(const float* a, const float* b, float* c, int m, int k, int n);
};

// Whether this CPU (and its operating system) can run the variant.
bool CpuSupports(InstructionSet isa);
// Whether this CPU can run the object encoder in `precision`: always for kFp32; for kBf16,
// AVX512-BF16 (CPUID leaf 7, sub-leaf 1) with AVX-512 F/VL/BW/DQ and the operating system's
// AVX-512 register state.
bool CpuSupports(Precision precision);
// The best variant this CPU supports (always an FP32 one: bf16 is chosen, never implied).
InstructionSet BestInstructionSet();
// The compiled variant; the caller checks CpuSupports() first. kBf16 exists for kAvx512 only
// (the caller checks that too): its table's gemm_abt is the FP32 AVX-512 one.
const EncoderKernels& KernelsFor(InstructionSet isa, Precision precision = Precision::kFp32);

}  // namespace sgalign::model::kernels
