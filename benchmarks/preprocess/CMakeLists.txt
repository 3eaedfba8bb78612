# Benchmarks of sgalign/preprocess. Figures are recorded in docs/preprocessing.md.
add_executable(preprocess_benchmark preprocess_benchmark.cpp)
target_link_libraries(preprocess_benchmark PRIVATE sgalign_preprocess benchmark::benchmark)
sgalign_target_warnings(preprocess_benchmark)
