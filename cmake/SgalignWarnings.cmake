# One warning set for every target of the project.
function(sgalign_target_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor
                                           -Wold-style-cast -Wcast-align -Wunused
                                           -Woverloaded-virtual
                                           -Wimplicit-fallthrough)
  if(SGALIGN_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

# A library of the project: sources, include root at the repository root, warnings on.
function(sgalign_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(${name} STATIC ${ARG_SOURCES})
  target_include_directories(${name} PUBLIC ${SGALIGN_SOURCE_ROOT})
  target_link_libraries(${name} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  sgalign_target_warnings(${name})
endfunction()

# A GoogleTest executable registered with CTest.
function(sgalign_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest_main GTest::gmock)
  target_compile_definitions(${name} PRIVATE
    SGALIGN_TEST_DATA_DIR="${SGALIGN_SOURCE_ROOT}/tests/data"
    SGALIGN_SHARED_DIR="${SGALIGN_SHARED_DIR}")
  sgalign_target_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
  sgalign_add_to_suites(${name})
endfunction()

# Adds `target` to sgalign_suite_<label> for each label of its test folder and the folders above
# (the folders' LABELS property, e.g. "service"), so that a build can make exactly the programs
# of some suites: cmake --build build --target sgalign_suite_service (the sanitized CI step).
function(sgalign_add_to_suites target)
  set(dir ${CMAKE_CURRENT_SOURCE_DIR})
  set(labels "")
  while(dir)
    get_property(dir_labels DIRECTORY ${dir} PROPERTY LABELS)
    list(APPEND labels ${dir_labels})
    get_property(dir DIRECTORY ${dir} PROPERTY PARENT_DIRECTORY)
  endwhile()
  list(REMOVE_DUPLICATES labels)
  foreach(label IN LISTS labels)
    if(NOT TARGET sgalign_suite_${label})
      add_custom_target(sgalign_suite_${label})
    endif()
    add_dependencies(sgalign_suite_${label} ${target})
  endforeach()
endfunction()
