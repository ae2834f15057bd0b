# agents: actor_critic (with a regulariser from the regularisers plugin), ppo, gail; the replay;
# trained_policy, a demonstrator driving with a trained actor-critic policy.
priorlab_add_plugin_core(priorlab_agents_core
  SOURCES replay.cpp common.cpp actor_critic.cpp ppo.cpp gail.cpp trained_policy.cpp
  LIBS priorlab_torch_common priorlab_demo_io)
priorlab_add_plugin(agents SOURCES plugin.cpp LIBS priorlab_agents_core)
