priorlab_add_test(test_agents SOURCES test_replay.cpp test_losses.cpp test_agents.cpp
  LIBS priorlab_agents_core priorlab_regularisers_core priorlab_env_classic_core priorlab_core)
add_dependencies(test_agents priorlab_plugins)
# GCC 12 flags a memmove of an empty vector inside libstdc++ (std::copy) as -Wnonnull.
target_compile_options(test_agents PRIVATE -Wno-nonnull)

# Learning tests: minutes each, run with `ctest -L slow` (docs/agents.md lists the results).
priorlab_add_test(test_agents_learning SOURCES test_learning.cpp
  LIBS priorlab_agents_core priorlab_regularisers_core priorlab_env_classic_core priorlab_core LABELS slow)
add_dependencies(test_agents_learning priorlab_plugins)

# The update benchmark (ctest -L bench): needs env_sumo and the priors plugin.
priorlab_add_test(test_agents_bench SOURCES test_bench_update.cpp
  LIBS priorlab_agents_core priorlab_core LABELS bench)
add_dependencies(test_agents_bench priorlab_plugins)
