# Reads a generated (or real, pre-processed the same way) benchmark: splits, sub-scenes, pairs,
# noise sets, whole scans and rescans (docs/benchmark-data.md); and its statistics.
sgalign_library(sgalign_dataset
  SOURCES benchmark_dataset.cpp benchmark_stats.cpp realism_stats.cpp
  PUBLIC_DEPS sgalign_core sgalign_io Eigen3::Eigen
  PRIVATE_DEPS nlohmann_json::nlohmann_json fmt::fmt)
