# Tests of client/: the Python client against a real sgalign-server, on the tiny benchmark that
# tests/tools generates (fixture cli_tiny).
if(NOT TARGET sgalign)
  return()
endif()

# The Python client against a real sgalign-server (the shipped models), with the stubs the build
# generated (client/python/CMakeLists.txt). Debian's /usr/bin/python3 with python3-grpcio,
# python3-protobuf and python3-numpy.
if(TARGET sgalign_python_stubs AND TARGET sgalign-server)
  add_test(NAME client_python_client_against_a_real_server
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python_client_test.py
                   $<TARGET_FILE:sgalign-server> ${SGALIGN_CLI_TINY} ${SGALIGN_SOURCE_ROOT}
                   ${CMAKE_BINARY_DIR}/client/python)
  set_tests_properties(client_python_client_against_a_real_server PROPERTIES
    FIXTURES_REQUIRED cli_tiny TIMEOUT 600 ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")
endif()

# `sgalign localize` against a real sgalign-server (the shipped models) on the tiny benchmark:
# the table, the JSON, and the errors of a bad MAP.
if(TARGET sgalign-server)
  add_test(NAME client_localize_command_against_a_real_server
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/localize_cli_test.sh $<TARGET_FILE:sgalign-server>
                   $<TARGET_FILE:sgalign> ${SGALIGN_CLI_TINY})
  set_tests_properties(client_localize_command_against_a_real_server PROPERTIES
    FIXTURES_REQUIRED cli_tiny TIMEOUT 300
    PASS_REGULAR_EXPRESSION "localize cli: localised")
endif()
