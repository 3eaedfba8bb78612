# Tests of the Redis backend against a real redis-server each test starts on a free loopback
# port (redis_server_fixture.h).
find_program(SGALIGN_REDIS_SERVER_BINARY redis-server REQUIRED)

add_library(sgalign_redis_test_fixture STATIC child_process.cpp redis_server_fixture.cpp)
target_include_directories(sgalign_redis_test_fixture PUBLIC ${SGALIGN_SOURCE_ROOT})
target_link_libraries(sgalign_redis_test_fixture PUBLIC sgalign_redis GTest::gtest)
target_compile_definitions(sgalign_redis_test_fixture PRIVATE
  SGALIGN_REDIS_SERVER_BINARY="${SGALIGN_REDIS_SERVER_BINARY}")
sgalign_target_warnings(sgalign_redis_test_fixture)

sgalign_test(redis_client_test
  SOURCES redis_config_test.cpp redis_connection_test.cpp redis_streams_test.cpp
          redis_server_fixture_test.cpp
  DEPS sgalign_redis sgalign_redis_test_fixture)

sgalign_test(redis_job_queue_test
  SOURCES redis_job_queue_test.cpp
  DEPS sgalign_redis sgalign_redis_test_fixture)

sgalign_test(redis_stores_test
  SOURCES redis_job_store_test.cpp redis_scene_store_test.cpp redis_job_admission_test.cpp
  DEPS sgalign_redis sgalign_redis_test_fixture)

# The service end to end over Redis: the front end in the test process, worker processes of
# `sgalign-scripted-worker` (the sgalign-worker process around a scripted pipeline).
add_executable(sgalign-scripted-worker scripted_worker_main.cpp scripted_pipeline.cpp)
target_include_directories(sgalign-scripted-worker PRIVATE ${SGALIGN_SOURCE_ROOT})
target_link_libraries(sgalign-scripted-worker PRIVATE sgalign_worker_process sgalign_geometry spdlog::spdlog
                                                      CLI11::CLI11)
sgalign_target_warnings(sgalign-scripted-worker)

sgalign_test(redis_service_test
  SOURCES redis_service_harness.cpp redis_end_to_end_test.cpp redis_fault_test.cpp
  DEPS sgalign_redis sgalign_redis_test_fixture sgalign_service_frontend PkgConfig::HTTPLIB)
target_compile_definitions(redis_service_test PRIVATE
  SGALIGN_SCRIPTED_WORKER_BINARY="$<TARGET_FILE:sgalign-scripted-worker>")
add_dependencies(redis_service_test sgalign-scripted-worker)

# The real sgalign-worker binary (random-init model) over Redis.
sgalign_test(redis_real_worker_test
  SOURCES redis_service_harness.cpp real_worker_test.cpp
  DEPS sgalign_redis sgalign_redis_test_fixture sgalign_service_frontend PkgConfig::HTTPLIB)
target_compile_definitions(redis_real_worker_test PRIVATE
  SGALIGN_SCRIPTED_WORKER_BINARY="$<TARGET_FILE:sgalign-scripted-worker>"
  SGALIGN_WORKER_BINARY="$<TARGET_FILE:sgalign-worker>")
add_dependencies(redis_real_worker_test sgalign-worker sgalign-scripted-worker)

# The service's end-to-end suite (../server_e2e_test.cpp), unchanged, over Redis: the fixture's
# backend factory (../server_fixture.h) is set by redis_server_e2e_backend.cpp. Its fixtures are
# renamed so that CTest tells the two runs apart (RedisServerE2eTest.*, ...).
sgalign_test(redis_server_e2e_test
  SOURCES ../server_e2e_test.cpp ../server_fixture.cpp redis_server_e2e_backend.cpp
  DEPS sgalign_redis sgalign_redis_test_fixture sgalign_service_frontend sgalign_service_testing
       sgalign_client PkgConfig::HTTPLIB nlohmann_json::nlohmann_json)
target_compile_definitions(redis_server_e2e_test PRIVATE
  ServerE2eTest=RedisServerE2eTest MalformedSceneTest=RedisMalformedSceneTest)

sgalign_test(worker_flags_test
  SOURCES worker_flags_test.cpp
  DEPS sgalign_worker_process)

# The change-detection end-to-end suite (../changes_e2e_test.cpp), unchanged, over Redis.
sgalign_test(redis_changes_e2e_test
  SOURCES ../changes_e2e_test.cpp ../server_fixture.cpp redis_server_e2e_backend.cpp
  DEPS sgalign_redis sgalign_redis_test_fixture sgalign_service_frontend sgalign_service_testing
       sgalign_client sgalign_test_support sgalign_eval_geometry
       PkgConfig::HTTPLIB nlohmann_json::nlohmann_json
       sgalign_service_worker sgalign_pipeline)  # the worker loop's scene fingerprints
target_compile_definitions(redis_changes_e2e_test PRIVATE ChangesE2eTest=RedisChangesE2eTest)

# Localize jobs (tests/service/localize_e2e_test.cpp, the real pipeline) over the Redis backend.
sgalign_test(redis_localize_e2e_test
  SOURCES ../localize_e2e_test.cpp ../server_fixture.cpp redis_server_e2e_backend.cpp
  DEPS sgalign_redis sgalign_redis_test_fixture sgalign_service_frontend sgalign_service_testing
       sgalign_client sgalign_pipeline sgalign_model sgalign_preprocess sgalign_eval_geometry
       sgalign_test_support PkgConfig::HTTPLIB nlohmann_json::nlohmann_json)
target_compile_definitions(redis_localize_e2e_test PRIVATE LocalizeE2eTest=RedisLocalizeE2eTest)
