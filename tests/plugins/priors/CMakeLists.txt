priorlab_add_test(test_priors SOURCES test_priors.cpp LIBS priorlab_priors_core priorlab_core)
add_dependencies(test_priors priorlab_plugins prior_probe)
target_compile_definitions(test_priors PRIVATE PRIORLAB_PRIOR_PROBE="$<TARGET_FILE:prior_probe>")
