# The service's overhead over the direct library call, and its throughput (docs/service.md).
# run_service_benchmark.sh runs it as the figures in the docs were made.
if(TARGET sgalign_redis AND TARGET sgalign_service_model)
  add_executable(service_benchmark service_benchmark.cpp)
  target_link_libraries(service_benchmark PRIVATE sgalign_service_frontend sgalign_service_model
    sgalign_redis sgalign_client sgalign_io sgalign_test_support CLI11::CLI11 fmt::fmt
    spdlog::spdlog nlohmann_json::nlohmann_json)
  sgalign_target_warnings(service_benchmark)
endif()

# A loopback load check of the front end (docs/reliability.md); not run by ctest.
if(TARGET sgalign_service_model)
  add_executable(service_load service_load.cpp)
  target_link_libraries(service_load PRIVATE sgalign_service_frontend sgalign_service_model
    sgalign_client sgalign_test_support CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json
    PkgConfig::HTTPLIB)
  sgalign_target_warnings(service_load)
endif()

# The soak of the Redis backend under worker and redis-server SIGKILLs (docs/reliability.md); not
# run by ctest. It runs the real sgalign-server and sgalign-worker binaries over a redis-server
# started as the Redis tests start theirs (tests/service/redis/redis_server_fixture.h).
if(TARGET sgalign_redis_test_fixture AND TARGET sgalign-worker)
  add_executable(redis_soak redis_soak.cpp soak_fleet.cpp)
  target_link_libraries(redis_soak PRIVATE sgalign_redis_test_fixture sgalign_redis sgalign_client
    sgalign_test_support CLI11::CLI11 fmt::fmt)
  target_compile_definitions(redis_soak PRIVATE
    SGALIGN_SERVER_BINARY="$<TARGET_FILE:sgalign-server>"
    SGALIGN_WORKER_BINARY="$<TARGET_FILE:sgalign-worker>")
  add_dependencies(redis_soak sgalign-server sgalign-worker)
  sgalign_target_warnings(redis_soak)
endif()
