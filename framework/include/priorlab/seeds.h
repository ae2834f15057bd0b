// Seeds for plugins: how to derive independent-looking streams from the Context::seed a
// component gets. A component names each stream it draws from (named_stream) or keeps a fixed
// constant of its own beside the code that uses it; either way the stream is the component's,
// and its value is fixed once results depend on it (changing one changes every result computed
// with it, and the stage keys of a results ledger). The host's own streams (a run's components,
// its episodes) live in the host (framework/src/core/host_seeds.h).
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

// A stream's number from its name: 64-bit FNV-1a of the name's bytes.
constexpr std::uint64_t stream_id(std::string_view name) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (char c : name) h = (h ^ static_cast<unsigned char>(c)) * 0x100000001b3ULL;
  return h;
}

// The stream a component calls `name` (for example "dropout", "exploration"), from its seed:
// two names give unrelated streams of one seed, one name the same stream on every machine.
constexpr std::uint64_t named_stream(std::uint64_t seed, std::string_view name) {
  return mix_seed(seed, stream_id(name));
}

}  // namespace priorlab
