# Benchmarks of sgalign/geometry. docs/geometry.md records their figures and commands.
add_executable(geometry_registration_bench registration_bench.cpp)
target_link_libraries(geometry_registration_bench PRIVATE sgalign_geometry sgalign_eval_geometry
                                                          sgalign_test_support)
sgalign_target_warnings(geometry_registration_bench)

add_executable(geometry_parameter_sweep parameter_sweep.cpp)
target_link_libraries(geometry_parameter_sweep PRIVATE sgalign_geometry sgalign_eval_geometry
                                                       sgalign_test_support)
sgalign_target_warnings(geometry_parameter_sweep)

add_executable(geometry_steps_bench steps_bench.cpp)
target_link_libraries(geometry_steps_bench PRIVATE sgalign_geometry sgalign_eval_geometry
                                                   sgalign_test_support sgalign_dataset)
sgalign_target_warnings(geometry_steps_bench)

# On a generated benchmark: node matches vs full cloud, the same pairs, one run.
if(TARGET sgalign_dataset)
  add_executable(geometry_pair_timing pair_timing.cpp)
  target_link_libraries(geometry_pair_timing PRIVATE sgalign_pipeline sgalign_geometry
                                                     sgalign_eval_geometry sgalign_model
                                                     sgalign_preprocess sgalign_dataset)
  sgalign_target_warnings(geometry_pair_timing)
endif()

# Verification + one-to-one assignment in Align / Register: overhead and RR, same pairs.
if(TARGET sgalign_dataset)
  add_executable(align_verification_timing align_verification_timing.cpp)
  target_link_libraries(align_verification_timing PRIVATE sgalign_pipeline sgalign_eval_geometry
                                                          sgalign_geometry_base sgalign_dataset)
  sgalign_target_warnings(align_verification_timing)
endif()
