# The service's tests. The label-matching pipeline is a test double for the plumbing only.
sgalign_library(sgalign_service_testing
  SOURCES label_matching_pipeline.cpp test_scenes.cpp
  PUBLIC_DEPS sgalign_core)

sgalign_test(service_store_test
  SOURCES embedded_job_queue_test.cpp embedded_stores_test.cpp
  DEPS sgalign_service_store)

sgalign_test(service_codec_test
  SOURCES scene_codec_test.cpp
  DEPS sgalign_service_codec sgalign_service_testing)

sgalign_test(service_worker_test
  SOURCES worker_loop_test.cpp
  DEPS sgalign_service_frontend sgalign_service_testing)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/redis/CMakeLists.txt)
  add_subdirectory(redis)
endif()

sgalign_test(service_e2e_test
  SOURCES server_e2e_test.cpp server_fixture.cpp
  DEPS sgalign_service_frontend sgalign_service_testing sgalign_client PkgConfig::HTTPLIB
       nlohmann_json::nlohmann_json)
