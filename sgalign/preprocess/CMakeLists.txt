# Pre-processing (method.md section 2): farthest point sampling, hull barycentres, relationship
# histograms, attribute vocabulary, SceneFeatures, and the feature export read by training.
find_package(Qhull CONFIG REQUIRED)

sgalign_library(sgalign_preprocess
  SOURCES deterministic_random.cpp farthest_point_sampling.cpp fps_kernel.cpp convex_hull.cpp
          quickhull.cpp qhull_corners.cpp
          kept_relationships.cpp structure_graph.cpp invariant_frame.cpp relationship_histogram.cpp
          attribute_vocabulary.cpp scene_features_builder.cpp graph_features.cpp feature_set_builder.cpp
          feature_export.cpp
  PUBLIC_DEPS sgalign_core Eigen3::Eigen
  PRIVATE_DEPS sgalign_io Qhull::qhull_r nlohmann_json::nlohmann_json Threads::Threads)

# The FPS kernel: -O3 so the lane loop vectorises in every target_clones variant, and no
# contraction into fused multiply-adds so that all variants round identically.
set_source_files_properties(fps_kernel.cpp PROPERTIES COMPILE_OPTIONS "-O3;-ffp-contract=off")
