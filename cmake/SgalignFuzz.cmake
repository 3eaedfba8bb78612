# SGALIGN_FUZZ=ON: checks that the compiler can build libFuzzer targets and instruments every
# target of the build for them. Included by the top-level CMakeLists.txt before any target exists.

if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang" OR NOT CMAKE_C_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR
    "SGALIGN_FUZZ=ON needs clang (libFuzzer is part of clang's runtime), but the compilers are "
    "${CMAKE_C_COMPILER_ID} ${CMAKE_C_COMPILER} and ${CMAKE_CXX_COMPILER_ID} "
    "${CMAKE_CXX_COMPILER}. Configure a fresh build folder with "
    "CC=clang CXX=clang++ cmake -S . -B build-fuzz -DSGALIGN_FUZZ=ON (fuzz/run.sh does).")
endif()

include(CheckCXXSourceCompiles)
set(CMAKE_REQUIRED_FLAGS "-fsanitize=fuzzer,address,undefined")
set(CMAKE_REQUIRED_LINK_OPTIONS "-fsanitize=fuzzer,address,undefined")
check_cxx_source_compiles([[
  #include <cstddef>
  #include <cstdint>
  extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t*, std::size_t) { return 0; }
]] SGALIGN_CAN_LINK_LIBFUZZER)
unset(CMAKE_REQUIRED_FLAGS)
unset(CMAKE_REQUIRED_LINK_OPTIONS)
if(NOT SGALIGN_CAN_LINK_LIBFUZZER)
  message(FATAL_ERROR
    "SGALIGN_FUZZ=ON: ${CMAKE_CXX_COMPILER} cannot link a program with "
    "-fsanitize=fuzzer,address,undefined. On Debian 12 the runtime is in the package "
    "libclang-rt-14-dev (scripts/install-deps.sh installs it).")
endif()

# The sanitizers of the fuzz targets, for the libraries and test suites as well (the top-level
# SGALIGN_SANITIZE block adds them to every target).
if(NOT SGALIGN_SANITIZE)
  set(SGALIGN_SANITIZE "address,undefined")
endif()
# Coverage instrumentation for libFuzzer in every library; only the fuzz targets link libFuzzer
# itself (fuzz/CMakeLists.txt). In the other programs the sanitizer runtime's no-op hooks take
# the instrumentation's calls.
add_compile_options(-fsanitize=fuzzer-no-link)
