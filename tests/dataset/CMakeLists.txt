# Tests of sgalign/dataset: the benchmark reader and its statistics, on a generated tiny
# benchmark (tests/generator/generated_benchmark.h) and on hand-written broken files.
sgalign_test(dataset_test
  SOURCES benchmark_dataset_test.cpp benchmark_stats_test.cpp realism_stats_test.cpp
  DEPS sgalign_dataset sgalign_generator sgalign_io nlohmann_json::nlohmann_json)
# One tiny benchmark per binary and seed, shared by its test processes (tests/generator/generated_benchmark.h).
target_compile_definitions(dataset_test PRIVATE SGALIGN_TINY_CACHE_DIR="${CMAKE_CURRENT_BINARY_DIR}/tiny-benchmarks")
