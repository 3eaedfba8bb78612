# The service: queue and stores (one interface, embedded and Redis backends), the worker loop,
# the gRPC + REST front end and `sgalign-server`.
#   job_record.h   the job lifecycle            queue/     JobQueue + embedded backend
#   store/         JobStore, SceneStore         backend.h  the three together
#   api/           proto <-> library types      metrics/   every Prometheus metric
#   worker/        WorkerLoop (backend-agnostic: sgalign-server and sgalign-worker run it)

# Interfaces and the embedded backend. No protobuf dependency: payloads are opaque bytes.
sgalign_library(sgalign_service_store
  SOURCES job_record.cpp backend.cpp queue/embedded_job_queue.cpp queue/job_admission.cpp
          store/embedded_stores.cpp store/job_store.cpp store/scene_keepalive.cpp
          store/tenant.cpp shutdown_signal.cpp
  PUBLIC_DEPS sgalign_core Threads::Threads
  PRIVATE_DEPS OpenSSL::Crypto fmt::fmt)

# sgalign.v1 messages <-> scene graphs, options and results; scene refs (SHA-256).
sgalign_library(sgalign_service_codec
  SOURCES api/scene_codec.cpp api/job_codec.cpp
  PUBLIC_DEPS sgalign_core sgalign_service_store sgalign_proto sgalign_proto_scene
              sgalign_change_detection sgalign_localization
  PRIVATE_DEPS OpenSSL::Crypto)

# Every metric, and the /metrics /healthz /readyz HTTP server that workers run too.
sgalign_library(sgalign_service_metrics
  SOURCES metrics/service_metrics.cpp metrics/metrics_http_server.cpp listen_address.cpp
  PUBLIC_DEPS sgalign_service_store prometheus-cpp::core
  PRIVATE_DEPS PkgConfig::HTTPLIB)

# The worker loop over any backend and any AlignmentPipeline.
sgalign_library(sgalign_service_worker
  SOURCES worker/worker_loop.cpp worker/scene_cache.cpp
  PUBLIC_DEPS sgalign_service_store sgalign_service_codec sgalign_service_metrics
  PRIVATE_DEPS sgalign_pipeline sgalign_change_detection sgalign_localization spdlog::spdlog)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/redis/CMakeLists.txt)
  add_subdirectory(redis)
endif()

# The front end: AlignmentApi and its gRPC and REST adapters, the server composition.
sgalign_library(sgalign_service_frontend
  SOURCES api/alignment_api.cpp api/job_watcher.cpp api/request_validation.cpp api/token_auth.cpp
          grpc/grpc_service.cpp rest/rest_gateway.cpp rest/rest_connection_queue.cpp
          rest/viewer_files.cpp
          server/alignment_server.cpp server/server_flags.cpp
  PUBLIC_DEPS sgalign_service_worker sgalign_service_codec sgalign_service_metrics
              gRPC::grpc++ CLI11::CLI11
  PRIVATE_DEPS gRPC::grpc++_reflection PkgConfig::HTTPLIB nlohmann_json::nlohmann_json
               spdlog::spdlog)

add_executable(sgalign-server server/server_main.cpp)
target_link_libraries(sgalign-server PRIVATE sgalign_service_frontend spdlog::spdlog CLI11::CLI11)
if(TARGET sgalign_redis)
  target_link_libraries(sgalign-server PRIVATE sgalign_redis)
  target_compile_definitions(sgalign-server PRIVATE SGALIGN_HAVE_REDIS)
endif()
if(TARGET sgalign_pipeline)
  # Which model the in-process workers serve (the shipped one, a given file, or random-init).
  sgalign_library(sgalign_service_model
    SOURCES server/served_model.cpp
    PUBLIC_DEPS sgalign_core sgalign_pipeline
    PRIVATE_DEPS sgalign_model sgalign_preprocess)
  target_link_libraries(sgalign-server PRIVATE sgalign_service_model)
  target_compile_definitions(sgalign-server PRIVATE SGALIGN_HAVE_PIPELINE)
endif()
sgalign_target_warnings(sgalign-server)

# The map viewer served at /viewer (service/rest/viewer_files.h): its page, script and style
# (rest/viewer/) and three.js with its orbit controls from Debian's libjs-three (installed by
# scripts/install-deps.sh; nothing is fetched at build or run time), copied into viewer/ next to
# sgalign-server, where the server finds them; `cmake --install` puts them in
# share/sgalign/viewer. SGALIGN_THREE_DIR points at another three.js of the same layout.
set(SGALIGN_THREE_DIR /usr/share/javascript/three CACHE PATH
    "three.js folder (three.min.js, examples/js/controls/OrbitControls.js)")
set(viewer_out ${CMAKE_CURRENT_BINARY_DIR}/viewer)
set(viewer_inputs ${CMAKE_CURRENT_SOURCE_DIR}/rest/viewer/index.html
                  ${CMAKE_CURRENT_SOURCE_DIR}/rest/viewer/viewer.js
                  ${CMAKE_CURRENT_SOURCE_DIR}/rest/viewer/viewer.css
                  ${SGALIGN_THREE_DIR}/three.min.js
                  ${SGALIGN_THREE_DIR}/examples/js/controls/OrbitControls.js)
if(EXISTS ${SGALIGN_THREE_DIR}/three.min.js AND
   EXISTS ${SGALIGN_THREE_DIR}/examples/js/controls/OrbitControls.js)
  set(viewer_outputs)
  foreach(input IN LISTS viewer_inputs)
    get_filename_component(name ${input} NAME)
    list(APPEND viewer_outputs ${viewer_out}/${name})
  endforeach()
  add_custom_command(
    OUTPUT ${viewer_outputs}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${viewer_out}
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${viewer_inputs} ${viewer_out}
    DEPENDS ${viewer_inputs}
    COMMENT "map viewer files (with ${SGALIGN_THREE_DIR}/three.min.js) into ${viewer_out}"
    VERBATIM)
  add_custom_target(sgalign_viewer ALL DEPENDS ${viewer_outputs})
  add_dependencies(sgalign-server sgalign_viewer)
  install(FILES ${viewer_outputs} DESTINATION share/sgalign/viewer)
else()
  message(WARNING "three.js not found in ${SGALIGN_THREE_DIR} (Debian package libjs-three, "
                  "scripts/install-deps.sh): sgalign-server is built without its map viewer")
endif()
