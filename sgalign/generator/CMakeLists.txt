# The 3RScan-like benchmark generator (benchmark.md): rooms, scans, rescans, camera trajectories,
# sub-scenes, pairs, noise sets and the writer of the benchmark layout (docs/benchmark-data.md).
sgalign_library(sgalign_generator
  SOURCES random.cpp catalogue.cpp shapes.cpp object_designs.cpp room_layout.cpp relationships.cpp
          scan_sampling.cpp camera.cpp subscenes.cpp capture.cpp rescans.cpp noise.cpp
          benchmark_writer.cpp benchmark_generator.cpp
  PUBLIC_DEPS sgalign_core sgalign_io Eigen3::Eigen
  PRIVATE_DEPS nlohmann_json::nlohmann_json fmt::fmt Threads::Threads)
