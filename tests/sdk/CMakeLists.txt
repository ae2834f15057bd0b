# A plugin library written outside priorlab, built against an installed priorlab only:
#   cmake -S tests/sdk -B build-sdk -DCMAKE_PREFIX_PATH=<prefix> && cmake --build build-sdk
# gives build-sdk/plugins/libsdk_example.so with two components: the environment line_world and
# the regulariser action_l2. docs/plugin_authoring.md walks through this project.
cmake_minimum_required(VERSION 3.25)
project(priorlab_sdk_example LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(priorlab REQUIRED)
# ctest then runs the conformance harness over the plugin (sdk_example.Conformance).
enable_testing()

# line_world needs only the SDK; action_l2 is a torch-side component (priorlab::torch).
priorlab_add_plugin(sdk_example SOURCES plugin.cpp line_world.cpp action_l2.cpp LIBS priorlab::torch)
