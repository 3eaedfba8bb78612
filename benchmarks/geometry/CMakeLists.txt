# Benchmarks of sgalign/geometry. docs/geometry.md records their figures and commands.
add_executable(geometry_registration_bench registration_bench.cpp)
target_link_libraries(geometry_registration_bench PRIVATE sgalign_geometry sgalign_eval_geometry
                                                          sgalign_geometry_testing)
sgalign_target_warnings(geometry_registration_bench)

add_executable(geometry_parameter_sweep parameter_sweep.cpp)
target_link_libraries(geometry_parameter_sweep PRIVATE sgalign_geometry sgalign_eval_geometry
                                                       sgalign_geometry_testing)
sgalign_target_warnings(geometry_parameter_sweep)
