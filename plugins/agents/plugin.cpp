// agents: the learning agents (actor_critic with its regularisers, rlpd and ibrl built from it, ppo,
// gail), and trained_policy, a demonstrator that drives with a trained actor-critic's policy.
#include "actor_critic.h"
#include "gail.h"
#include "ppo.h"
#include "trained_policy.h"

namespace {

using priorlab::Agent;
using priorlab::ComponentKind;
using priorlab::Context;
using priorlab::Demonstrator;
namespace a = priorlab::agents;

void require_spec(const Context& context, const char* name) {
  if (!context.env_spec) throw std::runtime_error(std::string(name) + ": no environment spec in the context");
}

const priorlab::LibraryDescriptor* describe() {
  static const priorlab::LibraryDescriptor descriptor{
      priorlab::kAbiVersion,
      "agents",
      "1.0.0",
      {{ComponentKind::agent, "actor_critic",
        "SAC-v1 actor-critic with a pluggable regulariser (entropy = SAC, value_penalty, policy_constraint)",
        a::ActorCritic::schema(),
        [](const nlohmann::json& c, const Context& ctx) {
          require_spec(ctx, "actor_critic");
          return priorlab::make_component<Agent, a::ActorCritic>(c, ctx);
        }},
       {ComponentKind::agent, "rlpd",
        "RLPD: the actor-critic as SAC with symmetric sampling from the demonstrations and LayerNorm critics",
        a::ActorCritic::rlpd_schema(),
        [](const nlohmann::json& c, const Context& ctx) {
          require_spec(ctx, "rlpd");
          return priorlab::make_component<Agent, a::ActorCritic>(c, ctx);
        }},
       {ComponentKind::agent, "ibrl",
        "IBRL: the actor-critic as SAC with the prior's mean as imitation actor, acting and bootstrapping by "
        "Q",
        a::ActorCritic::ibrl_schema(),
        [](const nlohmann::json& c, const Context& ctx) {
          require_spec(ctx, "ibrl");
          return priorlab::make_component<Agent, a::ActorCritic>(c, ctx);
        }},
       {ComponentKind::agent, "ppo", "PPO with the clipped surrogate and GAE", a::Ppo::schema(),
        [](const nlohmann::json& c, const Context& ctx) {
          require_spec(ctx, "ppo");
          return priorlab::make_component<Agent, a::Ppo>(c, ctx);
        }},
       {ComponentKind::agent, "gail",
        "GAIL: PPO generator rewarded by a discriminator against demonstrations", a::Gail::schema(),
        [](const nlohmann::json& c, const Context& ctx) {
          require_spec(ctx, "gail");
          return priorlab::make_component<Agent, a::Gail>(c, ctx);
        }},
       {ComponentKind::demonstrator, "trained_policy",
        "A trained actor-critic's policy driving as in its test episodes: a run's own states as "
        "demonstrations",
        a::TrainedPolicy::schema(), [](const nlohmann::json& c, const Context& ctx) {
          return priorlab::make_component<Demonstrator, a::TrainedPolicy>(c, ctx);
        }}}};
  return &descriptor;
}

}  // namespace

PRIORLAB_PLUGIN(describe)
