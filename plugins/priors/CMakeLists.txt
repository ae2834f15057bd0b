# priors: the expert prior pi_E fitted on demonstrations (paper Sec. III-B/C) and the
# behavioural-cloning agent that acts with it. Only the prior sources include LibTorch.
priorlab_add_plugin_core(priorlab_priors_core
  SOURCES mixture.cpp ensemble_prior.cpp bc_agent.cpp
  LIBS priorlab_torch_common priorlab_demo_io)
priorlab_add_plugin(priors SOURCES plugin.cpp LIBS priorlab_priors_core)
