# Tests of sgalign/preprocess.
sgalign_test(preprocess_test
  SOURCES farthest_point_sampling_test.cpp convex_hull_test.cpp structure_graph_test.cpp
          relationship_histogram_test.cpp attribute_vocabulary_test.cpp
          scene_features_builder_test.cpp hull_corners_test.cpp feature_export_test.cpp
          invariant_frame_test.cpp graph_features_test.cpp
  DEPS sgalign_preprocess sgalign_io)
