# regularisers: value_penalty, policy_constraint, entropy (priorlab/torch/regulariser.h).
priorlab_add_plugin_core(priorlab_regularisers_core SOURCES regularisers.cpp LIBS priorlab_torch_common)
priorlab_add_plugin(regularisers SOURCES plugin.cpp LIBS priorlab_regularisers_core)
