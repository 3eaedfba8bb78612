// The object encoder's kernels for the baseline instruction set (baseline x86-64 flags;
// sgalign/model/CMakeLists.txt). Eigen is renamed to a namespace private to this variant.
#define SGALIGN_KERNEL_NAMESPACE baseline
#define SGALIGN_KERNEL_ISA ::sgalign::model::kernels::InstructionSet::kBaseline
#define Eigen sgalign_eigen_baseline
#include "sgalign/model/encoder_kernels_impl.inc"
