// What sumo_env.cpp, traffic.cpp and top_view.cpp share inside env_sumo: the ego's SUMO ids and
// small helpers. Not a public header.
#pragma once

#include <chrono>
#include <string>

namespace priorlab::env_sumo::internal {

inline constexpr const char* kEgo = "ego";

// "<edge>_<index>" -> "<edge>" (SUMO's lane naming).
inline std::string edge_of_lane(const std::string& lane) {
  auto pos = lane.rfind('_');
  return pos == std::string::npos ? lane : lane.substr(0, pos);
}

inline double micros_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace priorlab::env_sumo::internal
