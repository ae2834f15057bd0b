# priorlab_add_plugin(NAME SOURCES src... [LIBS libs...])
# Builds plugins/NAME as the shared library priorlab_NAME in the build's plugin folder, with
# hidden visibility so that its Boost.DLL entry point is the only exported symbol (and, in a
# library built on priorlab::torch, bench update's matmul probe: framework/torch_common/matmul_census.h).
# Put the component code in a static library (priorlab_add_plugin_core) so tests can link it.
# Registers the ctest test Conformance.NAME: the conformance harness over the library.
function(priorlab_add_plugin name)
  cmake_parse_arguments(P "" "" "SOURCES;LIBS" ${ARGN})
  add_library(priorlab_${name} MODULE ${P_SOURCES})
  target_link_libraries(priorlab_${name} PRIVATE priorlab_abi ${P_LIBS})
  set_target_properties(priorlab_${name} PROPERTIES
    PREFIX "lib"
    LIBRARY_OUTPUT_DIRECTORY ${PRIORLAB_PLUGIN_DIR}
    CXX_VISIBILITY_PRESET hidden
    VISIBILITY_INLINES_HIDDEN ON)
  add_dependencies(priorlab_plugins priorlab_${name})
  install(TARGETS priorlab_${name} LIBRARY DESTINATION ${PRIORLAB_INSTALL_PLUGIN_DIR})
  # The conformance harness over this library's components (tests/conformance), as the installed
  # SDK's priorlab_add_plugin registers it for a third party's plugins.
  add_test(NAME Conformance.${name} COMMAND priorlab-conformance --library $<TARGET_FILE:priorlab_${name}>)
  set_tests_properties(Conformance.${name} PROPERTIES LABELS "unit;conformance" TIMEOUT 900
                       ENVIRONMENT "PRIORLAB_PLUGIN_PATH=;OPENBLAS_NUM_THREADS=1;OMP_NUM_THREADS=1")
endfunction()

# priorlab_add_plugin_core(NAME SOURCES src... [LIBS libs...]): the plugin's components as a
# static library with hidden visibility, linked into the plugin and into its tests.
function(priorlab_add_plugin_core name)
  cmake_parse_arguments(P "" "" "SOURCES;LIBS" ${ARGN})
  add_library(${name} STATIC ${P_SOURCES})
  target_link_libraries(${name} PUBLIC priorlab_abi ${P_LIBS})
  target_include_directories(${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  set_target_properties(${name} PROPERTIES
    CXX_VISIBILITY_PRESET hidden
    VISIBILITY_INLINES_HIDDEN ON)
endfunction()
