# Global mosaicking: the pair screening's cost curve (pair_screening_benchmark) and the N = 200
# run through the Redis backend (run_scale.sh). Figures: docs/mosaicking.md.
add_executable(pair_screening_benchmark pair_screening_benchmark.cpp)
target_link_libraries(pair_screening_benchmark PRIVATE sgalign_matching benchmark::benchmark)
sgalign_target_warnings(pair_screening_benchmark)
