// Run-time choice of the object encoder's kernel variant. Compiled with baseline x86-64 flags so
// that it runs on every CPU; only calls into a variant after checking the CPU supports it.
#include "sgalign/model/encoder_kernels.h"

#include <cpuid.h>

#include <bit>
#include <cmath>

namespace sgalign::model::kernels {

namespace baseline {
extern const EncoderKernels kKernels;
}
namespace avx2 {
extern const EncoderKernels kKernels;
}
namespace avx512 {
extern const EncoderKernels kKernels;
}
namespace avx512bf16 {
// The BF16 object encoder (encoder_kernels_avx512bf16.cpp); the rest of its table is avx512's.
void PoolObjectFeatures(const PointMlpView& mlp, const float* points, int num_objects,
                        int num_points, const float* origin, float* pooled, float* scratch);
}  // namespace avx512bf16

std::size_t PointMlpScratchFloats(int num_points) {
  const int block = num_points < kPointBlockRows ? num_points : kPointBlockRows;
  return static_cast<std::size_t>(block > 0 ? block : 0) * (kHidden0 + kHidden1 + kHidden2);
}

std::uint16_t FloatToBf16(float f) {
  const auto bits = std::bit_cast<std::uint32_t>(f);
  if (std::isnan(f)) return static_cast<std::uint16_t>((bits >> 16) | 0x40U);  // stays quiet NaN
  // Round to nearest, ties to even: add 0x7fff plus the lowest kept bit, then truncate (a carry
  // into the exponent is the correct rounding up, to infinity at the top).
  const std::uint32_t rounded = bits + 0x7fffU + ((bits >> 16) & 1U);
  return static_cast<std::uint16_t>(rounded >> 16);
}

float Bf16ToFloat(std::uint16_t b) {
  return std::bit_cast<float>(static_cast<std::uint32_t>(b) << 16);
}

void PackBf16Weights(const float* w, int out, int in, std::uint16_t* packed) {
  constexpr int kGroups = kBf16PanelColumns / 16;
  const int pairs = in / 2;
  std::size_t i = 0;
  for (int panel = 0; panel < out / kBf16PanelColumns; ++panel) {
    for (int p = 0; p < pairs; ++p) {
      for (int g = 0; g < kGroups; ++g) {
        for (int j = 0; j < 16; ++j) {
          const int row = panel * kBf16PanelColumns + 16 * g + j;
          for (int e = 0; e < 2; ++e) {
            packed[i++] = FloatToBf16(w[static_cast<std::ptrdiff_t>(row) * in + 2 * p + e]);
          }
        }
      }
    }
  }
}

std::string_view InstructionSetName(InstructionSet isa) {
  switch (isa) {
    case InstructionSet::kBaseline:
      return "baseline";
    case InstructionSet::kAvx2:
      return "avx2";
    case InstructionSet::kAvx512:
      return "avx512";
  }
  return "unknown";
}

std::string_view PrecisionName(Precision precision) {
  switch (precision) {
    case Precision::kFp32:
      return "fp32";
    case Precision::kBf16:
      return "bf16";
  }
  return "unknown";
}

bool CpuSupports(InstructionSet isa) {
  // __builtin_cpu_supports also checks that the operating system saves the wider registers
  // (XGETBV), so a feature reported here is usable.
  __builtin_cpu_init();
  switch (isa) {
    case InstructionSet::kBaseline:
      return true;
    case InstructionSet::kAvx2:
      return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
    case InstructionSet::kAvx512:
      return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl") &&
             __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  }
  return false;
}

namespace {

// AVX512-BF16 is CPUID leaf 7, sub-leaf 1, EAX bit 5. Read directly rather than through
// __builtin_cpu_supports("avx512bf16"): that feature lives in the second word of the run-time
// library's feature bits, where gcc's libgcc and clang's compiler-rt have not always agreed on
// the positions, and a clang build linked against libgcc could read the wrong bit.
bool CpuidHasAvx512Bf16() {
  unsigned int eax = 0;
  unsigned int ebx = 0;
  unsigned int ecx = 0;
  unsigned int edx = 0;
  if (__get_cpuid_max(0, nullptr) < 7) return false;
  if (__get_cpuid_count(7, 1, &eax, &ebx, &ecx, &edx) == 0) return false;
  return (eax & (1U << 5)) != 0;
}

}  // namespace

bool CpuSupports(Precision precision) {
  switch (precision) {
    case Precision::kFp32:
      return true;
    case Precision::kBf16:
      // The AVX-512 features through __builtin_cpu_supports, which also checks that the operating
      // system saves the AVX-512 state; the BF16 bit only adds instructions on that state.
      return CpuSupports(InstructionSet::kAvx512) && __builtin_cpu_supports("avx512bw") &&
             __builtin_cpu_supports("avx512dq") && CpuidHasAvx512Bf16();
  }
  return false;
}

InstructionSet BestInstructionSet() {
  if (CpuSupports(InstructionSet::kAvx512)) return InstructionSet::kAvx512;
  if (CpuSupports(InstructionSet::kAvx2)) return InstructionSet::kAvx2;
  return InstructionSet::kBaseline;
}

const EncoderKernels& KernelsFor(InstructionSet isa, Precision precision) {
  if (precision == Precision::kBf16) {
    // Built on first use (a function-local static), after every variant's constant table exists.
    static const EncoderKernels bf16{InstructionSet::kAvx512, Precision::kBf16,
                                     &avx512bf16::PoolObjectFeatures, avx512::kKernels.gemm_abt};
    return bf16;
  }
  switch (isa) {
    case InstructionSet::kAvx512:
      return avx512::kKernels;
    case InstructionSet::kAvx2:
      return avx2::kKernels;
    case InstructionSet::kBaseline:
      break;
  }
  return baseline::kKernels;
}

}  // namespace sgalign::model::kernels
