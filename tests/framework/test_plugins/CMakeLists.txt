# Plugins for the host's tests: bad ones (each failure the loader must name) in bad/, a good
# one outside the build's plugin folder in good/, components that break at run time in faulty/.
function(priorlab_test_plugin name folder)
  add_library(${name} MODULE ${name}.cpp)
  target_link_libraries(${name} PRIVATE priorlab_abi)
  set_target_properties(${name} PROPERTIES PREFIX "lib"
    LIBRARY_OUTPUT_DIRECTORY ${PRIORLAB_TEST_PLUGIN_DIR}/${folder}
    CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
endfunction()
priorlab_test_plugin(bad_abi bad)
priorlab_test_plugin(no_entry bad)
priorlab_test_plugin(throwing_descriptor bad)
priorlab_test_plugin(bad_components bad)
priorlab_test_plugin(good_extra good)
priorlab_test_plugin(faulty faulty)
add_custom_target(priorlab_test_plugins DEPENDS bad_abi no_entry throwing_descriptor bad_components good_extra faulty)
