# Tests of sgalign/model.
sgalign_test(model_test
  SOURCES safetensors_test.cpp modalities_test.cpp model_weights_test.cpp random_init_test.cpp
          layers_test.cpp encoder_kernels_test.cpp sgaligner_model_test.cpp
          invariant_embedding_test.cpp bf16_encoder_test.cpp
  DEPS sgalign_model sgalign_preprocess)

# The instruction-set variants of the object encoder's kernels must not share inline code with
# each other or with the rest of the program (sgalign/model/encoder_kernels.h): every symbol an
# object file of a variant exports must live in that variant's own namespaces.
add_test(NAME model_kernel_variants_share_no_inline_symbols
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_kernel_symbols.sh "$<TARGET_OBJECTS:sgalign_model>")

# Replaces malloc with a counting version, hence its own executable.
sgalign_test(model_allocation_test SOURCES allocation_test.cpp DEPS sgalign_model)

# Parity with an independent PyTorch implementation of the contract (needs the benchmark
# program, which writes the model and scene files; skipped without torch).
if(SGALIGN_BUILD_BENCHMARKS)
  add_test(NAME model_matches_pytorch_reference
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/pytorch_parity.sh $<TARGET_FILE:model_benchmark>
            ${SGALIGN_SOURCE_ROOT})
  set_tests_properties(model_matches_pytorch_reference PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
endif()

# `sgalign embed` run as a program on a feature export written by the pre-processing library.
if(TARGET sgalign AND TARGET sgalign_preprocess)
  sgalign_test(model_embed_command_test SOURCES embed_command_test.cpp
    DEPS sgalign_model sgalign_preprocess sgalign_io nlohmann_json::nlohmann_json fmt::fmt)
  target_compile_definitions(model_embed_command_test PRIVATE
    SGALIGN_BINARY="$<TARGET_FILE:sgalign>")
  add_dependencies(model_embed_command_test sgalign)
endif()
