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

# Localisation in a prior map (localization.h) and the map of a finished mosaic (mosaic_map.h):
# what a localize job runs, through the pipeline's Align and Register (the AlignmentPipeline
# interface only, no link to the model, so that the service's libraries can hold it).
sgalign_library(sgalign_localization
  SOURCES localization.cpp mosaic_map.cpp
  PUBLIC_DEPS sgalign_geometry sgalign_core Eigen3::Eigen)

# Change detection (change_detection.h): a rescan against its reference scan, through the
# pipeline's Register and Align (the AlignmentPipeline interface only: no link to the model, so
# the service's worker library can hold it), then an object-level classification.
sgalign_library(sgalign_change_detection
  SOURCES change_detection.cpp
  PUBLIC_DEPS sgalign_geometry sgalign_core Eigen3::Eigen
  PRIVATE_DEPS sgalign_matching)
