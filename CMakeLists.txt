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

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

add_compile_options(-Wall -Wextra)
if(PRIORLAB_WERROR)
  add_compile_options(-Werror)
endif()

# Every plugin library lands here; the host searches it first.
set(PRIORLAB_PLUGIN_DIR ${CMAKE_BINARY_DIR}/plugins)
set(PRIORLAB_TEST_PLUGIN_DIR ${CMAKE_BINARY_DIR}/test_plugins)

include(cmake/priorlab.cmake)

# Found here so that its imported targets are visible to the plugins and to the tests.
if(PRIORLAB_WITH_TORCH)
  find_package(Torch REQUIRED)
endif()

enable_testing()
add_subdirectory(framework)
add_subdirectory(plugins)
add_subdirectory(tests)
