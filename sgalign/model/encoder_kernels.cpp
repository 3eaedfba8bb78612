// Run-time choice of the object encoder's kernel variant. Compiled with baseline x86-64 flags so
// that it runs on every CPU; only calls into a variant after checking the CPU supports it.
#include "sgalign/model/encoder_kernels.h"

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

std::size_t PointMlpScratchFloats(int num_points) {
  const int block = num_points < kPointBlockRows ? num_points : kPointBlockRows;
  return static_cast<std::size_t>(block > 0 ? block : 0) * (kHidden0 + kHidden1 + kHidden2);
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

InstructionSet BestInstructionSet() {
  if (CpuSupports(InstructionSet::kAvx512)) return InstructionSet::kAvx512;
  if (CpuSupports(InstructionSet::kAvx2)) return InstructionSet::kAvx2;
  return InstructionSet::kBaseline;
}

const EncoderKernels& KernelsFor(InstructionSet isa) {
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
