// The object encoder's kernels for the avx512 instruction set (-mavx512f -mavx512vl -mavx2 -mfma;
// sgalign/model/CMakeLists.txt). Eigen is renamed to a namespace private to this variant.
#define SGALIGN_KERNEL_NAMESPACE avx512
#define SGALIGN_KERNEL_ISA ::sgalign::model::kernels::InstructionSet::kAvx512
#define Eigen sgalign_eigen_avx512
#include "sgalign/model/encoder_kernels_impl.inc"
