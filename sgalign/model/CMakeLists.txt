# SGAligner inference (method.md section 3). Start here: sgaligner_model.h.
#
# The object encoder's kernels are compiled once per instruction set and chosen at run time
# (encoder_kernels.h explains how the variants avoid sharing inline code). Only these files get
# -m flags; no PCL header (nor any project header that includes Eigen) may be included in them.
set_source_files_properties(encoder_kernels_avx2.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma")
# gcc 12 reports false -Wuninitialized / -Wmaybe-uninitialized inside its own avx512fintrin.h
# (the _mm*_undefined_* intrinsics are self-initialised by design, gcc bug 105593) when Eigen's
# AVX-512 packets are inlined; silenced for this one file only (clang has no
# -Wmaybe-uninitialized).
set_source_files_properties(encoder_kernels_avx512.cpp PROPERTIES
  COMPILE_OPTIONS
  "-mavx512f;-mavx512vl;-mavx2;-mfma;-Wno-uninitialized;$<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>")
# The BF16 object encoder (encoder_kernels.h, Precision::kBf16): AVX512-BF16 for
# _mm512_dpbf16_ps and _mm512_cvtne2ps_pbh, BW/DQ as every CPU with BF16 has them; the same
# suppressions for gcc's AVX-512 headers.
set_source_files_properties(encoder_kernels_avx512bf16.cpp PROPERTIES
  COMPILE_OPTIONS
  "-mavx512f;-mavx512vl;-mavx512bw;-mavx512dq;-mavx512bf16;-mavx2;-mfma;-Wno-uninitialized;$<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>")

sgalign_library(sgalign_model
  SOURCES encoder_kernels.cpp encoder_kernels_baseline.cpp encoder_kernels_avx2.cpp
          encoder_kernels_avx512.cpp encoder_kernels_avx512bf16.cpp
          safetensors.cpp modalities.cpp model_weights.cpp layers.cpp sgaligner_model.cpp
          random_init.cpp shipped_models.cpp
  PUBLIC_DEPS sgalign_core sgalign_preprocess Eigen3::Eigen
  PRIVATE_DEPS sgalign_io nlohmann_json::nlohmann_json fmt::fmt Threads::Threads)
