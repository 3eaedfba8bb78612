sgalign_test(pipeline_test SOURCES alignment_pipeline_test.cpp model_set_test.cpp frame_refinement_test.cpp
  DEPS sgalign_pipeline sgalign_frame_refinement sgalign_model sgalign_preprocess sgalign_geometry_testing
       sgalign_eval_geometry sgalign_dataset)
