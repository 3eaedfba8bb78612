# The `sgalign` command-line tool: the service client's subcommands here (one file each,
# cmd_*.cpp) and the offline ones from tools/ (sgalign_tools), in one program.
add_subdirectory(lib)  # sgalign_client: the C++ client library of the service
add_subdirectory(python)  # sgalign_client (Python): the Python client and its generated stubs
add_executable(sgalign sgalign_main.cpp cmd_upload.cpp cmd_align.cpp cmd_overlap.cpp
                       cmd_register.cpp cmd_mosaic.cpp cmd_jobs.cpp cmd_changes.cpp
                       cmd_localize.cpp)
target_include_directories(sgalign PRIVATE ${SGALIGN_SOURCE_ROOT})
target_link_libraries(sgalign PRIVATE sgalign_core sgalign_io sgalign_proto_scene CLI11::CLI11
                                      fmt::fmt)
target_link_libraries(sgalign PRIVATE sgalign_client_commands sgalign_tools)
sgalign_target_warnings(sgalign)
