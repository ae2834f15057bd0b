// `priorlab bench`: throughput figures for docs and benchmarks.
#pragma once

#include "core/json_util.h"
#include "core/plugin_registry.h"

namespace priorlab {

// Steps an environment with uniformly random actions (observations built), resetting at episode
// ends: {"steps_per_s" and "step_us" (resets included), "episode_step_us" (one step of an
// episode, resets excluded), "reset_ms" (one reset with its warm-up), ...the environment's
// profile() (env_sumo: sumo_step_us, render_us, vehicles_mean, vehicles_max)}.
json bench_env(PluginRegistry& registry, const json& env_block, long steps, std::uint64_t seed);

// Fills an agent with transitions from the environment (its own exploring actions) until it
// updates, then times `updates` calls of observe() that update: {"update_ms", "updates",
// "warmup_transitions", ...}. The agent is assembled as a run's is (assemble_run_agent), with ten
// short random episodes as its demonstrations and, when `prior_block` is not null, a prior of that
// kind fitted, with its block as given, on two of them (querying it costs the same as a well-fitted one).
json bench_update(PluginRegistry& registry, const json& env_block, const json& agent_block,
                  const json& prior_block, int updates, std::uint64_t seed, int threads, long max_warmup);

// Fits a prior as the prior stage does and times it: {"seconds_per_epoch_member" (the fit's wall
// time over the units of work it reports, "member_epochs": loading, every epoch's held-out NLL and
// the final query included), "fit_s", "frames" (training frames), "heldout_frames", ...}. The
// prior's block is its schema's "x-priorlab-bench" settings (the ensemble's: 2 epochs) with
// `prior_block` over them. The demonstrations are `demos` when given, else random driving in the
// environment, episodes of at most `length` steps until `frames` frames are written.
json bench_prior(PluginRegistry& registry, const json& env_block, const json& prior_block,
                 const std::string& demos, long frames, long length, std::uint64_t seed, int threads);

}  // namespace priorlab
