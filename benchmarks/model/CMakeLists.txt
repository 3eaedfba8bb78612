# Benchmarks of sgalign/model. Figures are recorded in docs/model-speed.md;
# run_model_speed.sh runs them next to the same model in PyTorch.
add_executable(model_benchmark model_benchmark.cpp)
target_link_libraries(model_benchmark PRIVATE sgalign_model sgalign_io benchmark::benchmark)
sgalign_target_warnings(model_benchmark)
