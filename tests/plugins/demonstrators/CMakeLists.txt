# Demonstrators against real SUMO and the pendulum: keyboard model, determinism, path geometry,
# left-turn styles on the 20 training flows (a few seconds), loading through the host.
if(PRIORLAB_WITH_SUMO)
  priorlab_add_test(test_demonstrators SOURCES test_demonstrators.cpp
    LIBS priorlab_demonstrators_core priorlab_env_sumo_core priorlab_env_classic_core priorlab_core)
  add_dependencies(test_demonstrators priorlab_plugins)
endif()
# The acceptance numbers on the 50 test flows (about 15 s): label "slow", not in the default run.
if(PRIORLAB_WITH_SUMO)
  priorlab_add_test(test_demonstrators_slow SOURCES test_demonstrators_slow.cpp
    LIBS priorlab_demonstrators_core priorlab_env_sumo_core priorlab_env_classic_core priorlab_core
    LABELS slow)
endif()
