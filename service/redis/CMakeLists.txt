# The Redis backend of the job queue and the stores (docs/redis-backend.md).
find_package(PkgConfig REQUIRED)
pkg_check_modules(HIREDIS REQUIRED IMPORTED_TARGET hiredis)

sgalign_library(sgalign_redis
  SOURCES redis_config.cpp redis_reply.cpp redis_connection.cpp redis_connection_pool.cpp
          redis_script.cpp redis_streams.cpp
  PUBLIC_DEPS sgalign_core Threads::Threads
  PRIVATE_DEPS PkgConfig::HIREDIS fmt::fmt)
