# Tests of client/: the offline commands' defaults (the shipped models, found as the server finds
# them) and the Python client against a real sgalign-server. They share one generated tiny
# benchmark (fixture client_tiny).
if(NOT TARGET sgalign)
  return()
endif()

set(SGALIGN_CLIENT_TINY ${CMAKE_CURRENT_BINARY_DIR}/client-tiny)
add_test(NAME client_cli_generates_tiny
         COMMAND $<TARGET_FILE:sgalign> generate --preset tiny --seed 3 --out ${SGALIGN_CLIENT_TINY}
                 --overwrite)
set_tests_properties(client_cli_generates_tiny PROPERTIES FIXTURES_SETUP client_tiny)

add_test(NAME client_offline_commands_default_to_shipped_models
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/offline_defaults_test.sh $<TARGET_FILE:sgalign>
                 ${SGALIGN_CLIENT_TINY})
set_tests_properties(client_offline_commands_default_to_shipped_models PROPERTIES
  FIXTURES_REQUIRED client_tiny TIMEOUT 300
  PASS_REGULAR_EXPRESSION "offline defaults: eval used the shipped sgalign-inv")
