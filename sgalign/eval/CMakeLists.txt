sgalign_library(sgalign_eval
  SOURCES node_matching_metrics.cpp bootstrap.cpp
  PUBLIC_DEPS sgalign_matching)

# Verified ranking and assignment metrics (verified_matching_metrics.h).
sgalign_library(sgalign_eval_verified
  SOURCES verified_matching_metrics.cpp
  PUBLIC_DEPS sgalign_match_verification sgalign_eval)

# The benchmark evaluation behind `sgalign eval`: needs the data set reader and the model.
if(TARGET sgalign_dataset)
  sgalign_library(sgalign_eval_report
    SOURCES node_matching_eval.cpp report.cpp
    PUBLIC_DEPS sgalign_eval sgalign_eval_verified sgalign_dataset sgalign_model sgalign_preprocess
                sgalign_pipeline sgalign_pipeline_options sgalign_eval_geometry
                nlohmann_json::nlohmann_json fmt::fmt)
endif()

# Overlap check, registration and mosaicking on a benchmark split, SGAligner's node matches vs
# the full-cloud baseline (geometry_eval.h): the geometry sections of `sgalign eval`.
if(TARGET sgalign_dataset)
  sgalign_library(sgalign_eval_geometry_report
    SOURCES geometry_eval.cpp
    PUBLIC_DEPS sgalign_pipeline sgalign_geometry sgalign_eval_geometry sgalign_dataset
                nlohmann_json::nlohmann_json
    PRIVATE_DEPS sgalign_eval sgalign_matching sgalign_pipeline_options fmt::fmt Threads::Threads)
endif()

# Global mosaicking on a benchmark split (mosaicking_eval.h): the mosaicking section of
# `sgalign eval`, through the serving pipeline's ScreenMosaic / Register / CombineMosaic.
if(TARGET sgalign_dataset)
  sgalign_library(sgalign_eval_mosaicking
    SOURCES mosaicking_eval.cpp
    PUBLIC_DEPS sgalign_pipeline sgalign_geometry sgalign_eval_geometry sgalign_dataset
                nlohmann_json::nlohmann_json
    PRIVATE_DEPS sgalign_eval fmt::fmt Threads::Threads)
endif()

# Change detection on a benchmark split's rescans (changes_eval.h): the changes section of
# `sgalign eval`, through the same AlignRescan / ClassifyAlignedRescan a changes job runs.
if(TARGET sgalign_dataset)
  sgalign_library(sgalign_eval_changes
    SOURCES changes_eval.cpp
    PUBLIC_DEPS sgalign_change_detection sgalign_pipeline sgalign_eval nlohmann_json::nlohmann_json
    PRIVATE_DEPS sgalign_eval_geometry sgalign_geometry sgalign_dataset fmt::fmt Threads::Threads)
endif()

# Localisation in a prior map (localization_eval.h): the paper's Table 7, rows (i) to (iii), the
# localization section of `sgalign eval`, through the localize job's Localize.
if(TARGET sgalign_dataset)
  sgalign_library(sgalign_eval_localization
    SOURCES localization_eval.cpp
    PUBLIC_DEPS sgalign_localization sgalign_pipeline sgalign_dataset nlohmann_json::nlohmann_json
    PRIVATE_DEPS sgalign_eval sgalign_eval_geometry sgalign_core fmt::fmt Threads::Threads)
endif()
