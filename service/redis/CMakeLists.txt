# The Redis backend of the job queue and the stores (docs/redis-backend.md). Start with
# redis_backend.h.
find_package(PkgConfig REQUIRED)
pkg_check_modules(HIREDIS REQUIRED IMPORTED_TARGET hiredis)

sgalign_library(sgalign_redis
  SOURCES redis_config.cpp redis_reply.cpp redis_connection.cpp redis_connection_pool.cpp
          redis_script.cpp redis_streams.cpp redis_errors.cpp redis_server_info.cpp
          redis_job_queue.cpp redis_job_store.cpp redis_job_admission.cpp redis_scene_store.cpp
          redis_backend.cpp
  PUBLIC_DEPS sgalign_core sgalign_service_store Threads::Threads
  PRIVATE_DEPS PkgConfig::HIREDIS fmt::fmt)
