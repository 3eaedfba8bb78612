# The shared-frame second pass (frame_refinement.h): used by the pipeline and by the evaluation.
sgalign_library(sgalign_frame_refinement
  SOURCES frame_refinement.cpp
  PUBLIC_DEPS sgalign_model sgalign_match_verification sgalign_matching sgalign_preprocess
              sgalign_geometry
              sgalign_core Eigen3::Eigen)

sgalign_library(sgalign_pipeline
  SOURCES alignment_pipeline.cpp feature_cache.cpp model_set.cpp
  PUBLIC_DEPS sgalign_core Eigen3::Eigen
  PRIVATE_DEPS sgalign_preprocess sgalign_model sgalign_matching sgalign_match_verification
               sgalign_frame_refinement sgalign_geometry sgalign_io)
