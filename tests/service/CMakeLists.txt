# The service's tests. The label-matching pipeline is a test double for the plumbing only.
# Every test here and in redis/ carries the label "service": `ctest -L service` runs them all.
set_property(DIRECTORY PROPERTY LABELS service)

sgalign_library(sgalign_service_testing
  SOURCES label_matching_pipeline.cpp test_scenes.cpp
  PUBLIC_DEPS sgalign_core
  PRIVATE_DEPS sgalign_matching sgalign_geometry)

sgalign_test(service_store_test
  SOURCES embedded_job_queue_test.cpp embedded_stores_test.cpp job_admission_test.cpp
  DEPS sgalign_service_store)

sgalign_test(service_codec_test
  SOURCES scene_codec_test.cpp
  DEPS sgalign_service_codec sgalign_service_testing)

sgalign_test(service_job_codec_test
  SOURCES job_codec_test.cpp mosaic_options_codec_test.cpp localize_codec_test.cpp
  DEPS sgalign_service_codec)

sgalign_test(service_job_watcher_test
  SOURCES job_watcher_test.cpp
  DEPS sgalign_service_frontend)

sgalign_test(service_worker_test
  SOURCES worker_loop_test.cpp
  DEPS sgalign_service_frontend sgalign_service_testing)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/redis/CMakeLists.txt)
  add_subdirectory(redis)
endif()
add_subdirectory(rest)  # docs/openapi.yaml against the REST gateway

sgalign_test(service_e2e_test
  SOURCES server_e2e_test.cpp server_fixture.cpp
  DEPS sgalign_service_frontend sgalign_service_testing sgalign_client PkgConfig::HTTPLIB
       nlohmann_json::nlohmann_json)

# Hostile bytes at the REST gateway over loopback (invalid UTF-8, not HTTP).
sgalign_test(service_rest_robustness_test
  SOURCES rest_robustness_test.cpp server_fixture.cpp
  DEPS sgalign_service_frontend sgalign_service_testing sgalign_client nlohmann_json::nlohmann_json)

# Every gRPC method and REST route against every kind of bad credentials.
sgalign_test(service_auth_matrix_test
  SOURCES auth_matrix_test.cpp server_fixture.cpp
  DEPS sgalign_service_frontend sgalign_service_testing sgalign_client PkgConfig::HTTPLIB)

# With the real pipeline and a randomly initialised model.
sgalign_test(service_real_pipeline_test
  SOURCES real_pipeline_e2e_test.cpp
  DEPS sgalign_service_frontend sgalign_client sgalign_pipeline sgalign_model sgalign_preprocess
       sgalign_test_support)

# Localize jobs through a real server (gRPC, the sync call, REST) with the real pipeline: scene
# maps, a mosaic job's map, bad requests.
sgalign_test(service_localize_e2e_test
  SOURCES localize_e2e_test.cpp server_fixture.cpp
  DEPS sgalign_service_frontend sgalign_service_testing sgalign_client sgalign_pipeline
       sgalign_model sgalign_preprocess sgalign_eval_geometry sgalign_test_support
       PkgConfig::HTTPLIB nlohmann_json::nlohmann_json)

sgalign_test(service_served_model_test
  SOURCES served_model_test.cpp
  DEPS sgalign_service_model sgalign_model sgalign_preprocess sgalign_test_support)

sgalign_test(service_server_flags_test
  SOURCES server_flags_test.cpp
  DEPS sgalign_service_frontend)

# sgalign-server as a process (needs the pipeline: it serves a random-init model).
sgalign_test(service_server_process_test
  SOURCES server_process_test.cpp
  DEPS PkgConfig::HTTPLIB nlohmann_json::nlohmann_json)
add_dependencies(service_server_process_test sgalign-server)
target_compile_definitions(service_server_process_test PRIVATE
  SGALIGN_SERVER_BINARY="$<TARGET_FILE:sgalign-server>")

# A burst of simultaneous REST connections: every one answered, OK or overloaded.
sgalign_test(service_rest_overload_test
  SOURCES rest_overload_test.cpp server_fixture.cpp
  DEPS sgalign_service_frontend sgalign_service_testing sgalign_client PkgConfig::HTTPLIB
       nlohmann_json::nlohmann_json)

# Change detection end to end over loopback gRPC and REST (changes_e2e_test.cpp).
sgalign_test(service_changes_e2e_test
  SOURCES changes_e2e_test.cpp server_fixture.cpp
  DEPS sgalign_service_frontend sgalign_service_testing sgalign_client sgalign_test_support
       sgalign_eval_geometry PkgConfig::HTTPLIB nlohmann_json::nlohmann_json
       sgalign_service_worker sgalign_pipeline)  # the worker loop's scene fingerprints

# Change detection's options and results through the codec (changes_codec_test.cpp).
sgalign_test(service_changes_codec_test
  SOURCES changes_codec_test.cpp
  DEPS sgalign_service_codec)
