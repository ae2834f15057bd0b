find_package(GTest REQUIRED)
include(GoogleTest)

# priorlab_add_test(NAME SOURCES src... LIBS libs... [LABELS labels...])
# Tests run from the build folder with PRIORLAB_PLUGIN_PATH cleared so that only the build's own
# plugins are seen. The default run (tools/test) excludes the label "slow".
function(priorlab_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
  target_compile_definitions(${name} PRIVATE
    PRIORLAB_TEST_PLUGIN_DIR="${PRIORLAB_TEST_PLUGIN_DIR}"
    PRIORLAB_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    PRIORLAB_TEST_BINARY_DIR="${CMAKE_BINARY_DIR}")
  set(labels ${T_LABELS})
  if(NOT labels)
    set(labels unit)
  endif()
  gtest_discover_tests(${name} PROPERTIES LABELS "${labels}"
                       ENVIRONMENT "PRIORLAB_PLUGIN_PATH=;OPENBLAS_NUM_THREADS=1;OMP_NUM_THREADS=1"
                       DISCOVERY_TIMEOUT 60)
endfunction()

add_subdirectory(framework)
add_subdirectory(plugins)
add_subdirectory(conformance)
if(PRIORLAB_WITH_PYTHON)
  add_subdirectory(python)
endif()

# The installed SDK as a third party uses it: install, build tests/sdk against it, run a manifest
# of its plugins through the installed binary (tests/sdk/run_sdk_test.sh).
if(PRIORLAB_WITH_TORCH AND PRIORLAB_WITH_SUMO)
  add_test(NAME Sdk.InstalledPriorlabBuildsAndRunsAnOutOfTreePlugin
           COMMAND ${PROJECT_SOURCE_DIR}/tests/sdk/run_sdk_test.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR})
  set_tests_properties(Sdk.InstalledPriorlabBuildsAndRunsAnOutOfTreePlugin PROPERTIES
    LABELS "unit;sdk" TIMEOUT 900
    ENVIRONMENT "PRIORLAB_PLUGIN_PATH=;OPENBLAS_NUM_THREADS=1;OMP_NUM_THREADS=1;PRIORLAB_PYTHON_PRELOAD=${PRIORLAB_SANITIZER_PRELOAD}")
endif()

# Formatting: every tracked C++ file as clang-format 14 writes it (.clang-format), and the check
# really fails on a file that is not (a misformatted copy written at configure time).
find_program(PRIORLAB_CLANG_FORMAT clang-format-14)
if(PRIORLAB_CLANG_FORMAT)
  add_test(NAME Format.TrackedSourcesAreClangFormatted COMMAND ${PROJECT_SOURCE_DIR}/tools/format --check)
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/misformatted.cpp "int  f( int x ){return x;}\n")
  add_test(NAME Format.CheckFailsOnAMisformattedFile
           COMMAND ${PROJECT_SOURCE_DIR}/tools/format --check ${CMAKE_CURRENT_BINARY_DIR}/misformatted.cpp)
  set_tests_properties(Format.CheckFailsOnAMisformattedFile PROPERTIES WILL_FAIL TRUE)
  set_tests_properties(Format.TrackedSourcesAreClangFormatted Format.CheckFailsOnAMisformattedFile PROPERTIES
                       LABELS unit)
endif()
