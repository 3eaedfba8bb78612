// The object encoder's kernels for the avx2 instruction set (-mavx2 -mfma;
// sgalign/model/CMakeLists.txt). Eigen is renamed to a namespace private to this variant.
#define SGALIGN_KERNEL_NAMESPACE avx2
#define SGALIGN_KERNEL_ISA ::sgalign::model::kernels::InstructionSet::kAvx2
#define Eigen sgalign_eigen_avx2
#include "sgalign/model/encoder_kernels_impl.inc"
