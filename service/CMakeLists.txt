# The service: queue and stores (one interface, embedded and Redis backends), the worker loop,
# the gRPC + REST front end and `sgalign-server`.
#   job_record.h      the job lifecycle           queue/  JobQueue + embedded backend
#   store/            JobStore, SceneStore        backend.h  the three together
#   worker/           WorkerLoop (backend-agnostic, used by sgalign-server and sgalign-worker)

# Interfaces and the embedded backend. No protobuf dependency: payloads are opaque bytes.
sgalign_library(sgalign_service_store
  SOURCES job_record.cpp
  PUBLIC_DEPS sgalign_core Threads::Threads)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/redis/CMakeLists.txt)
  add_subdirectory(redis)
endif()
