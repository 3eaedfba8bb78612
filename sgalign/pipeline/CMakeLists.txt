# The pose search (pose_search.h): the hypothesis-and-verify loop of the pipeline's Align.
sgalign_library(sgalign_pose_search
  SOURCES pose_search.cpp pose_search_config.cpp
  PUBLIC_DEPS sgalign_model sgalign_match_verification sgalign_matching sgalign_preprocess
              sgalign_geometry
              sgalign_core Eigen3::Eigen)

# The API's options -> the matching and geometry configs (options.h): the pipeline, the evaluation
# and the offline tools translate a request the same way.
sgalign_library(sgalign_pipeline_options
  SOURCES options.cpp
  PUBLIC_DEPS sgalign_match_verification sgalign_matching sgalign_geometry sgalign_core
  PRIVATE_DEPS sgalign_pose_search)

sgalign_library(sgalign_pipeline
  SOURCES alignment_pipeline.cpp feature_cache.cpp model_set.cpp
  PUBLIC_DEPS sgalign_core Eigen3::Eigen
  PRIVATE_DEPS sgalign_pipeline_options sgalign_preprocess sgalign_model sgalign_matching
               sgalign_match_verification sgalign_pose_search sgalign_geometry sgalign_io)
