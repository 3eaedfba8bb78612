sgalign_test(eval_test SOURCES node_matching_metrics_test.cpp bootstrap_test.cpp DEPS sgalign_eval)
sgalign_test(verified_matching_metrics_test SOURCES verified_matching_metrics_test.cpp
  DEPS sgalign_eval_verified)

if(TARGET sgalign_eval_geometry_report)
  sgalign_test(geometry_eval_test SOURCES geometry_eval_test.cpp
    DEPS sgalign_eval_geometry_report sgalign_generator sgalign_model sgalign_preprocess)
  # The shipped models, for the test of the registration's recorded fitness.
  target_compile_definitions(geometry_eval_test PRIVATE SGALIGN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

# The node-matching section of `sgalign eval` on the generated tiny benchmark.
if(TARGET sgalign_eval_report AND TARGET sgalign_generator)
  sgalign_test(node_matching_eval_test SOURCES node_matching_eval_test.cpp
    DEPS sgalign_eval_report sgalign_generator sgalign_model sgalign_pipeline fmt::fmt)
endif()

# The change-detection evaluation on the generated tiny benchmark (changes_eval.h).
if(TARGET sgalign_eval_changes AND TARGET sgalign_generator)
  sgalign_test(changes_eval_test SOURCES changes_eval_test.cpp
    DEPS sgalign_eval_changes sgalign_generator sgalign_dataset)
endif()

# The localisation evaluation's scenarios on the generated tiny benchmark (localization_eval.h).
if(TARGET sgalign_eval_localization AND TARGET sgalign_generator)
  sgalign_test(localization_eval_test SOURCES localization_eval_test.cpp
    DEPS sgalign_eval_localization sgalign_generator sgalign_dataset)
endif()

# The mosaicking evaluation's batch of many rooms and evidence grid, with an oracle pipeline
# (mosaicking_eval.h).
if(TARGET sgalign_eval_mosaicking AND TARGET sgalign_generator)
  sgalign_test(mosaicking_eval_test SOURCES mosaicking_eval_test.cpp
    DEPS sgalign_eval_mosaicking sgalign_generator sgalign_dataset)
endif()
