# The offline subcommands of `sgalign` (tools/commands.h): inspect, generate, stats, features,
# embed, eval and tune, one file per subcommand (tune is in cmd_eval.cpp). They run the library
# in-process; the `sgalign` executable (client/CMakeLists.txt) links them beside the service
# client's subcommands.
sgalign_library(sgalign_tools
  SOURCES commands.cpp cmd_inspect.cpp cmd_generate.cpp cmd_stats.cpp cmd_features.cpp
          cmd_embed.cpp cmd_eval.cpp model_options.cpp
  PUBLIC_DEPS CLI11::CLI11
  PRIVATE_DEPS sgalign_core sgalign_pipeline_options fmt::fmt nlohmann_json::nlohmann_json)
foreach(lib sgalign_io sgalign_preprocess sgalign_generator sgalign_dataset sgalign_model
            sgalign_eval_report sgalign_eval_geometry_report sgalign_eval_mosaicking
            sgalign_eval_localization
            sgalign_eval_changes)
  if(TARGET ${lib})
    target_link_libraries(sgalign_tools PRIVATE ${lib})
  endif()
endforeach()
