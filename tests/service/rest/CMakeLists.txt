# docs/openapi.yaml, the OpenAPI description of the REST facade, against the gateway's routes
# and a real sgalign-server (Debian's /usr/bin/python3 with python3-yaml).
if(TARGET sgalign_python_stubs AND TARGET sgalign-server)
  add_test(NAME rest_openapi_matches_the_gateway
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/openapi_test.py
                   $<TARGET_FILE:sgalign-server> ${SGALIGN_SOURCE_ROOT}
                   ${CMAKE_BINARY_DIR}/client/python)
  set_tests_properties(rest_openapi_matches_the_gateway PROPERTIES TIMEOUT 300
                       ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")
endif()
