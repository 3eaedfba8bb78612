# The pose search (pose_search.h): the hypothesis-and-verify loop of the pipeline's Align.
sgalign_library(sgalign_pose_search
  SOURCES pose_search.cpp
  PUBLIC_DEPS sgalign_model sgalign_match_verification sgalign_matching sgalign_preprocess
              sgalign_geometry
              sgalign_core Eigen3::Eigen)

sgalign_library(sgalign_pipeline
  SOURCES alignment_pipeline.cpp feature_cache.cpp model_set.cpp
  PUBLIC_DEPS sgalign_core Eigen3::Eigen
  PRIVATE_DEPS sgalign_preprocess sgalign_model sgalign_matching sgalign_match_verification
               sgalign_pose_search sgalign_geometry sgalign_io)
