cmake_minimum_required(VERSION 3.25)
# C is enabled because PCL's config loads VTK, whose MPI target needs it.
project(sgalign VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

# ccache, when installed, makes rebuilds in other build folders and clones nearly free: paths are
# rewritten relative to the source folder and the build folder is not hashed.
find_program(SGALIGN_CCACHE ccache)
if(SGALIGN_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CMAKE_COMMAND} -E env CCACHE_BASEDIR=${CMAKE_CURRENT_SOURCE_DIR}
      CCACHE_NOHASHDIR=1 ${SGALIGN_CCACHE})
  set(CMAKE_C_COMPILER_LAUNCHER ${CMAKE_CXX_COMPILER_LAUNCHER})
endif()

option(SGALIGN_WERROR "Treat compiler warnings as errors" OFF)
option(SGALIGN_BUILD_TESTS "Build the GoogleTest suites" ON)
option(SGALIGN_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
# Sanitizers for every target of the build, e.g. -DSGALIGN_SANITIZE=address,undefined (docs/
# reliability.md). Any undefined behaviour ends the test that hit it instead of being reported.
set(SGALIGN_SANITIZE "" CACHE STRING "Comma-separated -fsanitize= list; empty: none")
# The libFuzzer targets of fuzz/ (docs/reliability.md, "Fuzzing"). clang only. Every library is
# then compiled with libFuzzer's coverage instrumentation (-fsanitize=fuzzer-no-link) and, unless
# SGALIGN_SANITIZE says otherwise, with address,undefined; the test suites of the same build run
# sanitized too (the instrumentation's hooks are no-ops without libFuzzer).
option(SGALIGN_FUZZ "Build the libFuzzer targets of fuzz/ (needs clang)" OFF)
if(SGALIGN_FUZZ)
  include(${CMAKE_CURRENT_SOURCE_DIR}/cmake/SgalignFuzz.cmake)
endif()
if(SGALIGN_SANITIZE)
  add_compile_options(-fsanitize=${SGALIGN_SANITIZE} -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${SGALIGN_SANITIZE})
  if(SGALIGN_SANITIZE MATCHES "undefined")
    add_compile_options(-fno-sanitize-recover=undefined)
  endif()
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(SgalignWarnings)

find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
# The service: gRPC + Protobuf (no CMake config for Protobuf on Debian 12: FindProtobuf),
# prometheus-cpp, OpenSSL (scene refs are SHA-256), cpp-httplib (pkg-config only).
find_package(Protobuf REQUIRED)
find_package(gRPC CONFIG REQUIRED)
find_package(prometheus-cpp CONFIG REQUIRED)
find_package(OpenSSL REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)

# Everything includes from the repository root: #include "sgalign/core/status.h".
set(SGALIGN_SOURCE_ROOT ${CMAKE_CURRENT_SOURCE_DIR})
set(SGALIGN_SHARED_DIR ${CMAKE_CURRENT_SOURCE_DIR}/../shared CACHE PATH "Shared reference folder")

add_subdirectory(sgalign)
add_subdirectory(proto)
add_subdirectory(service)
add_subdirectory(worker)
add_subdirectory(tools)  # the offline subcommands of `sgalign`
add_subdirectory(client)

# `cmake --install`: the binaries in bin/, the shipped models with their vocabulary in
# share/sgalign/models/, where an installed binary looks for them (sgalign/model/shipped_models.h),
# so that `sgalign eval`, `sgalign-server` and the worker run without --model.
install(TARGETS sgalign sgalign-server sgalign-worker RUNTIME DESTINATION bin)
file(GLOB SGALIGN_SHIPPED_MODELS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/models/*.safetensors)
install(FILES ${SGALIGN_SHIPPED_MODELS} ${CMAKE_CURRENT_SOURCE_DIR}/data/vocab/attributes-v1.txt
        DESTINATION share/sgalign/models)

# Synthetic scenes for the tests and the benchmarks (tests/support), built for either.
if(SGALIGN_BUILD_TESTS OR SGALIGN_BUILD_BENCHMARKS)
  add_subdirectory(tests/support)
endif()

if(SGALIGN_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()

if(SGALIGN_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(benchmarks)
endif()

if(SGALIGN_FUZZ)
  add_subdirectory(fuzz)
endif()
