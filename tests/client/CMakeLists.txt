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

# The Python client against a real sgalign-server (the shipped models), with the stubs the build
# generated (client/python/CMakeLists.txt). Debian's /usr/bin/python3 with python3-grpcio,
# python3-protobuf and python3-numpy.
if(TARGET sgalign_python_stubs AND TARGET sgalign-server)
  add_test(NAME client_python_client_against_a_real_server
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python_client_test.py
                   $<TARGET_FILE:sgalign-server> ${SGALIGN_CLIENT_TINY} ${SGALIGN_SOURCE_ROOT}
                   ${CMAKE_BINARY_DIR}/client/python)
  set_tests_properties(client_python_client_against_a_real_server PROPERTIES
    FIXTURES_REQUIRED client_tiny TIMEOUT 600 ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")
endif()
