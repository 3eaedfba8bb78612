# `sgalign-worker`: the WorkerLoop over the Redis backend, as its own process.
#   worker_flags.h    flags and SGALIGN_* environment variables
#   worker_process.h  the process body (signals, metrics, drain), shared with the test worker
sgalign_library(sgalign_worker_process
  SOURCES worker_flags.cpp worker_process.cpp
  PUBLIC_DEPS sgalign_redis sgalign_service_worker sgalign_service_metrics CLI11::CLI11
  PRIVATE_DEPS spdlog::spdlog)

add_executable(sgalign-worker worker_main.cpp)
target_link_libraries(sgalign-worker PRIVATE sgalign_worker_process sgalign_service_model
                                             spdlog::spdlog CLI11::CLI11)
sgalign_target_warnings(sgalign-worker)
