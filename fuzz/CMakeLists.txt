# libFuzzer targets (SGALIGN_FUZZ=ON, clang; docs/reliability.md, "Fuzzing"). Each parses
# untrusted bytes through the project's own entry point:
#   fuzz_npy             data.npy: ParseNpy, SubscanFromNpy, the scene a labelled cloud becomes
#   fuzz_ply             PLY (ascii, binary both endians): ParsePlyVertices, the labelled scene
#   fuzz_scene_json      the project's scene-graph JSON, and its writer's output read back
#   fuzz_rscan_json      3DSSG objects.json + relationships.json: LoadRScanRoot on tests/data
#   fuzz_node_link       networkx node-link JSON (graph only), and its writer's output read back
#   fuzz_scene_proto     sgalign.v1.SceneGraph bytes: ValidatedScene, the stored form read back
#   fuzz_submit_job_json SubmitJobRequest JSON: ParseRequestJson, AlignmentApi::SubmitJob
#   fuzz_rest_http       raw HTTP at the REST gateway of an in-process server over loopback
# fuzz/run.sh builds them, makes the seed corpora (sgalign-fuzz-seeds) and runs them.
if(NOT SGALIGN_BUILD_TESTS)
  message(FATAL_ERROR "SGALIGN_FUZZ=ON needs SGALIGN_BUILD_TESTS=ON: fuzz_rest_http and the "
                      "seed maker use the service's test pipeline and scenes (tests/service)")
endif()

# One fuzz target: libFuzzer's main and the sanitizers (the libraries it links were compiled
# with -fsanitize=fuzzer-no-link and the same sanitizers: cmake/SgalignFuzz.cmake).
function(sgalign_fuzzer name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_include_directories(${name} PRIVATE ${SGALIGN_SOURCE_ROOT})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_compile_definitions(${name} PRIVATE SGALIGN_TEST_DATA_DIR="${SGALIGN_SOURCE_ROOT}/tests/data")
  sgalign_target_warnings(${name})
  add_dependencies(sgalign_fuzzers ${name})
endfunction()

add_custom_target(sgalign_fuzzers)

sgalign_fuzzer(fuzz_npy SOURCES npy_fuzzer.cpp DEPS sgalign_io)
sgalign_fuzzer(fuzz_ply SOURCES ply_fuzzer.cpp DEPS sgalign_io)
sgalign_fuzzer(fuzz_scene_json SOURCES scene_json_fuzzer.cpp DEPS sgalign_io)
sgalign_fuzzer(fuzz_rscan_json SOURCES rscan_json_fuzzer.cpp DEPS sgalign_io)
sgalign_fuzzer(fuzz_node_link SOURCES node_link_fuzzer.cpp DEPS sgalign_io)
sgalign_fuzzer(fuzz_scene_proto SOURCES scene_proto_fuzzer.cpp
  DEPS sgalign_service_frontend sgalign_service_codec)
sgalign_fuzzer(fuzz_submit_job_json SOURCES submit_job_json_fuzzer.cpp
  DEPS sgalign_service_frontend)
sgalign_fuzzer(fuzz_rest_http SOURCES rest_http_fuzzer.cpp
  DEPS sgalign_service_frontend sgalign_service_testing nlohmann_json::nlohmann_json
       spdlog::spdlog)

# Writes the seed corpora that the project's own writers and test scenes make (fuzz/run.sh
# adds the committed fixtures of tests/data).
add_executable(sgalign-fuzz-seeds make_seeds.cpp)
target_include_directories(sgalign-fuzz-seeds PRIVATE ${SGALIGN_SOURCE_ROOT})
target_link_libraries(sgalign-fuzz-seeds PRIVATE sgalign_io sgalign_service_frontend
                                                 sgalign_service_testing)
sgalign_target_warnings(sgalign-fuzz-seeds)
add_dependencies(sgalign_fuzzers sgalign-fuzz-seeds)
