# docs/openapi.yaml, the OpenAPI description of the REST facade, against the gateway's routes
# and a real sgalign-server (Debian's /usr/bin/python3 with python3-yaml).
if(TARGET sgalign_python_stubs AND TARGET sgalign-server)
  add_test(NAME rest_openapi_matches_the_gateway
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/openapi_test.py
                   $<TARGET_FILE:sgalign-server> ${SGALIGN_SOURCE_ROOT}
                   ${CMAKE_BINARY_DIR}/client/python)
  # Label cli: it runs the built programs (sgalign-server, the generator of the document), so
  # the normal build runs it, not the sanitized suites (scripts/test-sanitized.sh).
  set_tests_properties(rest_openapi_matches_the_gateway PROPERTIES TIMEOUT 300
                       ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1" LABELS cli)
endif()

# The map viewer (/viewer) in headless Chromium (Debian's chromium, found on PATH when the test
# runs): a mosaic and an align job of generated sub-scans drawn, no console error, points in
# the screenshot.
if(TARGET sgalign_viewer AND TARGET sgalign-server AND TARGET sgalign)
  add_test(NAME rest_viewer_draws_a_mosaic_and_a_pair_in_headless_chromium
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/viewer_test.py
                   $<TARGET_FILE:sgalign-server> $<TARGET_FILE:sgalign> ${SGALIGN_SOURCE_ROOT})
  set_tests_properties(rest_viewer_draws_a_mosaic_and_a_pair_in_headless_chromium PROPERTIES
                       TIMEOUT 180 ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1" LABELS cli)
endif()

# The viewer's files, the --viewer-dir flag and the /viewer routes of an in-process server.
sgalign_test(service_viewer_files_test
  SOURCES viewer_files_test.cpp ../server_fixture.cpp
  DEPS sgalign_service_frontend sgalign_service_testing sgalign_client PkgConfig::HTTPLIB)
