# Benchmarks of sgalign/generator. Figures are recorded in docs/benchmark-data.md.
add_executable(generator_benchmark generator_benchmark.cpp)
target_link_libraries(generator_benchmark PRIVATE sgalign_generator benchmark::benchmark)
sgalign_target_warnings(generator_benchmark)
