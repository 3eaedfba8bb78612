# The service: queue and stores (one interface, embedded and Redis backends), the worker loop,
# the gRPC + REST front end and `sgalign-server`.
#   job_record.h   the job lifecycle            queue/     JobQueue + embedded backend
#   store/         JobStore, SceneStore         backend.h  the three together
#   api/           proto <-> library types      metrics/   every Prometheus metric
#   worker/        WorkerLoop (backend-agnostic: sgalign-server and sgalign-worker run it)

# Interfaces and the embedded backend. No protobuf dependency: payloads are opaque bytes.
sgalign_library(sgalign_service_store
  SOURCES job_record.cpp backend.cpp queue/embedded_job_queue.cpp store/embedded_stores.cpp
  PUBLIC_DEPS sgalign_core Threads::Threads)

# sgalign.v1 messages <-> scene graphs, options and results; scene refs (SHA-256).
sgalign_library(sgalign_service_codec
  SOURCES api/scene_codec.cpp api/job_codec.cpp
  PUBLIC_DEPS sgalign_core sgalign_service_store sgalign_proto
  PRIVATE_DEPS OpenSSL::Crypto)

sgalign_library(sgalign_service_metrics
  SOURCES metrics/service_metrics.cpp
  PUBLIC_DEPS sgalign_service_store prometheus-cpp::core)

# The worker loop over any backend and any AlignmentPipeline.
sgalign_library(sgalign_service_worker
  SOURCES worker/worker_loop.cpp worker/scene_cache.cpp
  PUBLIC_DEPS sgalign_service_store sgalign_service_codec sgalign_service_metrics
  PRIVATE_DEPS spdlog::spdlog)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/redis/CMakeLists.txt)
  add_subdirectory(redis)
endif()
