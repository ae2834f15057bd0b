# priors: the expert prior pi_E fitted on demonstrations (paper Sec. III-B/C) and the
# behavioural-cloning agent that acts with it. Only the prior sources include LibTorch.
priorlab_add_plugin_core(priorlab_priors_core
  SOURCES mixture.cpp ensemble_prior.cpp bc_agent.cpp
  LIBS priorlab_torch_common priorlab_demo_io)
priorlab_add_plugin(priors SOURCES plugin.cpp LIBS priorlab_priors_core)

# What a fitted ensemble's three priors say about states: std on and off the demonstrations,
# NLL on held-out demonstrations (docs/priors.md, "What the priors are").
# --policy reads a run's best policy with the agents' own loader (trained_policy.h).
add_executable(prior_probe tools/prior_probe.cpp)
target_link_libraries(prior_probe PRIVATE priorlab_priors_core priorlab_agents_core)
