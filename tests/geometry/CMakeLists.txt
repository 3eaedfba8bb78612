# Tests of sgalign/geometry: constructed cases with known answers.
sgalign_test(geometry_metrics_test
  SOURCES geometry_base_test.cpp registration_metrics_test.cpp reconstruction_metrics_test.cpp
  DEPS sgalign_eval_geometry sgalign_test_support)
sgalign_test(geometry_registration_test
  SOURCES robust_fit_test.cpp feature_matching_test.cpp registration_test.cpp coarse_alignment_test.cpp mosaic_test.cpp
          object_icp_test.cpp
  DEPS sgalign_geometry sgalign_eval_geometry sgalign_test_support)
sgalign_test(geometry_pose_graph_test
  SOURCES pose_graph_test.cpp
  DEPS sgalign_geometry sgalign_eval_geometry sgalign_test_support)
