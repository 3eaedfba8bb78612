sgalign_test(pipeline_test SOURCES alignment_pipeline_test.cpp model_set_test.cpp pose_search_test.cpp
                            options_test.cpp graph_only_test.cpp
  DEPS sgalign_pipeline sgalign_pipeline_options sgalign_pose_search sgalign_model sgalign_preprocess sgalign_test_support
       sgalign_eval_geometry sgalign_dataset)

# The pipeline's defaults are the fixed points `sgalign tune` recorded in docs/tune/.
sgalign_test(shipped_thresholds_test SOURCES shipped_thresholds_test.cpp
  DEPS sgalign_pipeline nlohmann_json::nlohmann_json)
target_compile_definitions(shipped_thresholds_test PRIVATE SGALIGN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Localisation in a prior map and the map of a mosaic (localization.h, mosaic_map.h).
sgalign_test(localization_test SOURCES localization_test.cpp
  DEPS sgalign_localization sgalign_pipeline sgalign_model sgalign_preprocess sgalign_eval_geometry
       sgalign_test_support)

# Change detection's classification on constructed rescans (change_detection.h).
sgalign_test(change_detection_test SOURCES change_detection_test.cpp
  DEPS sgalign_change_detection sgalign_eval_geometry sgalign_test_support)
