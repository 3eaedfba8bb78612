# The `sgalign` command-line tool: one file per subcommand (cmd_*.cpp).
add_subdirectory(lib)  # sgalign_client: the C++ client library of the service
add_subdirectory(python)  # sgalign_client (Python): the Python client and its generated stubs
add_executable(sgalign sgalign_main.cpp cmd_inspect.cpp cmd_generate.cpp cmd_stats.cpp
                       cmd_features.cpp cmd_embed.cpp
                       cmd_upload.cpp cmd_align.cpp cmd_overlap.cpp cmd_register.cpp
                       cmd_mosaic.cpp cmd_jobs.cpp cmd_eval.cpp model_options.cpp)
target_include_directories(sgalign PRIVATE ${SGALIGN_SOURCE_ROOT})
target_link_libraries(sgalign PRIVATE sgalign_core CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json)
target_link_libraries(sgalign PRIVATE sgalign_client_commands sgalign_service_codec)
foreach(lib sgalign_io sgalign_preprocess sgalign_generator sgalign_dataset sgalign_model
            sgalign_eval_report sgalign_eval_geometry_report)
  if(TARGET ${lib})
    target_link_libraries(sgalign PRIVATE ${lib})
  endif()
endforeach()
sgalign_target_warnings(sgalign)
