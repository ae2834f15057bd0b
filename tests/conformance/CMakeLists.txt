# The conformance harness (conformance.cpp says what it checks): the executable
# bin/priorlab-conformance, installed beside priorlab for third-party plugins' tests. Each
# plugin's Conformance.NAME test runs it (cmake/priorlab.cmake).
add_executable(priorlab-conformance conformance.cpp)
target_link_libraries(priorlab-conformance PRIVATE priorlab_core GTest::gtest)
if(PRIORLAB_WITH_TORCH)
  target_link_libraries(priorlab-conformance PRIVATE ${TORCH_LIBRARIES})
  target_compile_options(priorlab-conformance PRIVATE ${TORCH_CXX_FLAGS})
  target_compile_definitions(priorlab-conformance PRIVATE PRIORLAB_CONFORMANCE_TORCH)
endif()
set_target_properties(priorlab-conformance PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
add_dependencies(priorlab-conformance priorlab_plugins)
install(TARGETS priorlab-conformance RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# The harness fails where a component breaks its contract: tests/framework/test_plugins' faulty
# components, configured to break, each caught by the check that names the breach (and the same
# environment unbroken passes).
set(faulty ${PRIORLAB_TEST_PLUGIN_DIR}/faulty/libfaulty.so)
function(conformance_catches name pattern)
  add_test(NAME Conformance.Catches${name} COMMAND priorlab-conformance --library ${faulty} ${ARGN})
  set_tests_properties(Conformance.Catches${name} PROPERTIES LABELS "unit;conformance"
                       PASS_REGULAR_EXPRESSION "${pattern}" ENVIRONMENT "PRIORLAB_PLUGIN_PATH=")
endfunction()
conformance_catches(AnEnvironmentWritingPastItsObservation "faulty_env' wrote past its observation of 12 bytes"
                    --config "faulty_env={\"fault\": \"overflow\", \"at_step\": 5}"
                    --gtest_filter=Environment.faulty_env.*)
conformance_catches(AnEnvironmentWithANanObservation "faulty_env' wrote observation\\[1\\] = inf"
                    --config "faulty_env={\"fault\": \"nan_obs\", \"at_step\": 5}"
                    --gtest_filter=Environment.faulty_env.*)
conformance_catches(APriorAnsweringNan "Value of: std::isfinite\\(answer"
                    --config "nan_prior={\"good_queries\": 0, \"answer\": \"nan\"}" --gtest_filter=Prior.*)
add_test(NAME Conformance.FaultyEnvironmentUnbrokenPasses
         COMMAND priorlab-conformance --library ${faulty} --gtest_filter=Environment.faulty_env.*)
set_tests_properties(Conformance.FaultyEnvironmentUnbrokenPasses PROPERTIES LABELS "unit;conformance"
                     ENVIRONMENT "PRIORLAB_PLUGIN_PATH=")
add_dependencies(priorlab-conformance priorlab_test_plugins)
