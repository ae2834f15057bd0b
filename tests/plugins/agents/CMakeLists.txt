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

# fp32 against bf16 encoder matmuls, learning on the left turn, three seeds (slow: about 20 min;
# skipped, exit 77, without AVX512_BF16).
add_test(NAME Learning.Bf16EncodersLearnWhatFp32EncodersLearn
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/bf16_learning.sh $<TARGET_FILE:priorlab> ${PROJECT_SOURCE_DIR})
set_tests_properties(Learning.Bf16EncodersLearnWhatFp32EncodersLearn PROPERTIES
  LABELS "slow" SKIP_RETURN_CODE 77 TIMEOUT 5400
  ENVIRONMENT "PRIORLAB_PLUGIN_PATH=;OPENBLAS_NUM_THREADS=1;OMP_NUM_THREADS=1")
