// The host's seed streams: the Context::seed of each component of a run, and the seed of each
// episode's reset. Their values are fixed (changing one changes every result computed with it,
// and the stage keys of the results ledger stay); a plugin's own streams are its own (the SDK's
// priorlab/seeds.h says how to derive them).
#pragma once

#include <cstdint>

#include "priorlab/seeds.h"

namespace priorlab {

namespace seeds {

// --- The host: Context::seed of each component of a run (mix_seed(base, stream)) ---
// The environment of the train stage and of the eval stage (base: the run seed).
inline constexpr std::uint64_t train_env = 1, eval_env = 11;
// The agent, in training and in testing alike, so both build the same one (base: the run seed).
inline constexpr std::uint64_t agent = 2;
// The demonstrator and its environment (base: demos.seed, not the run seed).
inline constexpr std::uint64_t demos = 21;
// The prior (base: prior.seed, shared by every run seed).
inline constexpr std::uint64_t prior = 31;

// --- The host: the seed each episode's reset gets ---
constexpr std::uint64_t train_episode(std::uint64_t run_seed, long episode) {
  return mix_seed(run_seed, 1000000 + static_cast<std::uint64_t>(episode));
}
constexpr std::uint64_t eval_episode(std::uint64_t run_seed, long episode) {
  return mix_seed(run_seed ^ 0x5eed5eedULL, 2000000 + static_cast<std::uint64_t>(episode));
}
// Attempt `attempt` of a demonstration collection (base: demos.seed).
constexpr std::uint64_t demo_episode(std::uint64_t demos_seed, long attempt) {
  return mix_seed(demos_seed, 3000000 + static_cast<std::uint64_t>(attempt));
}
// Episode `index` of `priorlab demos evaluate`.
constexpr std::uint64_t demo_evaluation_episode(std::uint64_t seed, long index) {
  return mix_seed(seed, 4000000 + static_cast<std::uint64_t>(index));
}
// `priorlab bench`: episode `index` of a timing loop, and of the random episodes it fits a prior on.
constexpr std::uint64_t bench_episode(std::uint64_t seed, long index) {
  return mix_seed(seed, static_cast<std::uint64_t>(index));
}
constexpr std::uint64_t bench_fit_episode(std::uint64_t seed, long index) {
  return mix_seed(seed, 100 + static_cast<std::uint64_t>(index));
}

}  // namespace seeds
}  // namespace priorlab
