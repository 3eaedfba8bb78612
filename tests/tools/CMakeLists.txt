# Tests of tools/: the offline commands' defaults (the shipped models, found as the server finds
# them), on the tiny benchmark `sgalign generate` writes (fixture cli_tiny, SGALIGN_CLI_TINY,
# shared with the Python client's test in tests/client).
if(NOT TARGET sgalign)
  return()
endif()

add_test(NAME tools_cli_generates_tiny
         COMMAND $<TARGET_FILE:sgalign> generate --preset tiny --seed 3 --out ${SGALIGN_CLI_TINY}
                 --overwrite)
set_tests_properties(tools_cli_generates_tiny PROPERTIES FIXTURES_SETUP cli_tiny)

add_test(NAME tools_offline_commands_default_to_shipped_models
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/offline_defaults_test.sh $<TARGET_FILE:sgalign>
                 ${SGALIGN_CLI_TINY})
set_tests_properties(tools_offline_commands_default_to_shipped_models PROPERTIES
  FIXTURES_REQUIRED cli_tiny TIMEOUT 300
  PASS_REGULAR_EXPRESSION "offline defaults: eval used the shipped sgalign-inv")

add_test(NAME tools_install_lays_out_binaries_and_shipped_models
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${PROJECT_BINARY_DIR} ${SGALIGN_CLI_TINY})
set_tests_properties(tools_install_lays_out_binaries_and_shipped_models PROPERTIES
  FIXTURES_REQUIRED cli_tiny TIMEOUT 300
  PASS_REGULAR_EXPRESSION "install: the installed sgalign found the shipped models")
