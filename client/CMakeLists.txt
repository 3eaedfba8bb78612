add_executable(sgalign sgalign_main.cpp cmd_inspect.cpp cmd_generate.cpp cmd_stats.cpp cmd_features.cpp)
target_include_directories(sgalign PRIVATE ${SGALIGN_SOURCE_ROOT})
target_link_libraries(sgalign PRIVATE sgalign_core CLI11::CLI11 fmt::fmt)
sgalign_target_warnings(sgalign)
