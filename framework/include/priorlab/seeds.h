// Every seed priorlab derives, named, in one place: the host's streams for a run's components
// and episodes, and the plugins' own streams inside a component. A new stream gets a name here
// rather than a constant where it is used; the values of the existing ones are fixed (changing
// one changes every result computed with it, and the stage keys of the results ledger stay).
#pragma once

#include <cstdint>
#include <string_view>

namespace priorlab {

// SplitMix64's finaliser of x + golden ratio: a well-spread 64-bit value from any input.
constexpr std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

// Stream `stream` of a seed: independent-looking seeds from one.
constexpr std::uint64_t mix_seed(std::uint64_t seed, std::uint64_t stream) {
  return splitmix64(seed + 0x9E3779B97F4A7C15ULL * stream);
}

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

// --- Inside components (base: the component's Context::seed) ---
// Agents: torch's sampling generator beside the std:: engine seeded with the base itself.
constexpr std::uint64_t agent_torch_sampling(std::uint64_t seed) { return seed ^ 0x9e3779b97f4a7c15ULL; }
// GAIL: the discriminator's and generator's initialisation (torch::manual_seed).
constexpr std::uint64_t gail_initialisation(std::uint64_t seed) { return seed + 1; }
// BC: its sampling engine (explore: sample).
constexpr std::uint64_t bc_sampling(std::uint64_t seed) { return seed ^ 0xBC0A6E47ULL; }
// The ensemble prior: member m's initialisation, and the order it sees the data in.
constexpr std::uint64_t ensemble_member(std::uint64_t seed, int member) {
  return splitmix64(splitmix64(seed) + 0x632BE59BD9B4E019ULL * static_cast<std::uint64_t>(member + 1));
}
constexpr std::uint64_t ensemble_data_order(std::uint64_t seed, int member) {
  return ensemble_member(seed, member) ^ 0xD47A0DE5ULL;
}
// Demonstration datasets: the held-out split and the action noise.
constexpr std::uint64_t demo_heldout_split(std::uint64_t seed) { return splitmix64(seed ^ 0x5EED5B1175ULL); }
constexpr std::uint64_t demo_action_noise(std::uint64_t seed) { return splitmix64(seed ^ 0xA55A0015EULL); }
// env_sumo: the flow an unflowed reset picks, and the traffic's own stream of an episode.
constexpr std::uint64_t sumo_flow_choice(std::uint64_t episode_seed) { return splitmix64(episode_seed); }
constexpr std::uint64_t sumo_traffic(std::uint64_t episode_seed) { return splitmix64(episode_seed ^ 0x5deece66dULL); }
// env_sumo's make_flows: the route file of flow `index` of a scenario's split (FNV-style steps).
constexpr std::uint64_t sumo_flow_file(std::string_view scenario, bool test_split, int index, std::uint64_t seed) {
  std::uint64_t h = seed;
  for (char c : scenario) h = h * 1099511628211ULL ^ static_cast<unsigned char>(c);
  h = h * 1099511628211ULL ^ (test_split ? 2U : 1U);
  h = h * 1099511628211ULL ^ static_cast<std::uint64_t>(index);
  return h;
}

}  // namespace seeds
}  // namespace priorlab
