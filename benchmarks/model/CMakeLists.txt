# Benchmarks of sgalign/model. Figures are recorded in docs/model-speed.md;
# run_model_speed.sh runs them next to the same model in PyTorch.
add_executable(model_benchmark model_benchmark.cpp)
target_link_libraries(model_benchmark PRIVATE sgalign_model sgalign_io benchmark::benchmark)
sgalign_target_warnings(model_benchmark)

# The BF16 object encoder against FP32 on every sub-scene of a benchmark split (per-object
# cosine of the embeddings; docs/model-speed.md, "BF16 object encoder").
add_executable(model_embedding_parity embedding_parity.cpp)
target_link_libraries(model_embedding_parity PRIVATE sgalign_model sgalign_dataset
                      sgalign_preprocess fmt::fmt)
sgalign_target_warnings(model_embedding_parity)
