cmake_minimum_required(VERSION 3.25)
project(priorlab VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(PRIORLAB_WERROR "Treat warnings as errors" OFF)
option(PRIORLAB_WITH_TORCH "Build the LibTorch plugins (priors, agents)" ON)
option(PRIORLAB_WITH_SUMO "Build the SUMO driving environments" ON)
option(PRIORLAB_WITH_PYTHON "Build the Python package (pybind11)" ON)
# AddressSanitizer + UndefinedBehaviorSanitizer over everything of ours (tools/test --sanitize;
# docs/testing.md). Third-party libraries stay uninstrumented; tools/sanitizer.supp says which
# of their reports are suppressed and why.
option(PRIORLAB_SANITIZE "Build with -fsanitize=address,undefined" OFF)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

add_compile_options(-Wall -Wextra)
if(PRIORLAB_WERROR)
  add_compile_options(-Werror)
endif()
if(PRIORLAB_SANITIZE)
  # -fno-sanitize-recover: a UBSan finding fails the test that provoked it instead of scrolling by.
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
  # Debian's python3 is not instrumented: its tests preload the runtime before our module.
  execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libasan.so
                  OUTPUT_VARIABLE PRIORLAB_ASAN_RUNTIME OUTPUT_STRIP_TRAILING_WHITESPACE)
  execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libubsan.so
                  OUTPUT_VARIABLE PRIORLAB_UBSAN_RUNTIME OUTPUT_STRIP_TRAILING_WHITESPACE)
  set(PRIORLAB_SANITIZER_PRELOAD "LD_PRELOAD=${PRIORLAB_ASAN_RUNTIME}:${PRIORLAB_UBSAN_RUNTIME}")
endif()

include(GNUInstallDirs)
# The build tree is laid out as an install is (bin/, lib/priorlab/plugins/, share/priorlab/), so
# that the binary finds its plugins and data relative to itself in both.
set(PRIORLAB_PLUGIN_DIR ${CMAKE_BINARY_DIR}/lib/priorlab/plugins)
set(PRIORLAB_SHARE_DIR ${CMAKE_BINARY_DIR}/share/priorlab)
set(PRIORLAB_INSTALL_PLUGIN_DIR ${CMAKE_INSTALL_LIBDIR}/priorlab/plugins)
set(PRIORLAB_INSTALL_SHARE_DIR ${CMAKE_INSTALL_DATADIR}/priorlab)
# The paper's numbers, for reports beside ours, and its results site's layout (report --site).
configure_file(docs/paper_results.json ${PRIORLAB_SHARE_DIR}/paper_results.json COPYONLY)
configure_file(experiments/paper/site.layout.json ${PRIORLAB_SHARE_DIR}/paper_site.json COPYONLY)
set(PRIORLAB_TEST_PLUGIN_DIR ${CMAKE_BINARY_DIR}/test_plugins)

include(cmake/priorlab.cmake)

# Found here so that its imported targets are visible to the plugins and to the tests.
if(PRIORLAB_WITH_TORCH)
  find_package(Torch REQUIRED)
endif()

enable_testing()
add_subdirectory(framework)
# The shared torch library of the prior and agent plugins (not a plugin itself).
if(PRIORLAB_WITH_TORCH)
  add_subdirectory(framework/torch_common)
endif()
add_subdirectory(plugins)
if(PRIORLAB_WITH_PYTHON)
  add_subdirectory(python)
endif()
add_subdirectory(tests)
include(cmake/install.cmake)
