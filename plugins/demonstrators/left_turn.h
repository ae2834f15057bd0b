// Scripted left-turn drivers for env_sumo's `left_turn` (the paper's unprotected left turn,
// Sec. V-A): two styles of the same rule set, pressing keys on a KeyboardDriver.
//
// Every step the driver asks the conflict predictor (driving.h) whether "go now" is safe: the
// ego accelerates along its path (SC lane 1 -> junction -> CW lane 0) at the key pace, every
// other vehicle keeps its speed, and the ego must clear each one's path with `gap_s` seconds to
// spare before it arrives (and `gap_behind_s` after it has passed), until the ego is
// `clear_after_m` into CW. Otherwise:
// - aggressive: never stops before the junction: it creeps (`creep_speed` m/s) over the stop
//   line up to `creep_distance_m` into the junction, short of the first main-road lane, and
//   goes as soon as the (short) gap allows; main-road traffic has to brake for it.
// - conservative: brakes to a full stop `stop_margin_m` before the stop line, looks at least
//   `min_wait_s`, and goes only with a long gap in both directions, at a lower `cruise` speed.
//   After `patience_s` more without one (heavy traffic) it edges forward as the aggressive
//   driver creeps and takes `edge_gap_s` gaps, counting braking traffic as yielding.
// Once across the stop line and going it does not stop in the junction; car following keeps
// a safe distance to vehicles ahead on its path throughout.
#pragma once

#include <nlohmann/json.hpp>

#include "driving.h"
#include "priorlab/parameters.h"

namespace priorlab::demonstrators {

// The two styles' settings: the rows of LeftTurnConfig::parameters (left_turn.cpp) give each
// field of a style its default, range and meaning; a field a style has no row for is 0 (unused
// by that style).
struct LeftTurnConfig {
  bool aggressive = true;
  double gap_s, gap_behind_s;
  double cruise;            // m/s
  double approach_speed;    // m/s before the junction while it is not clear
  double creep_speed;       // m/s
  double entry_speed;       // m/s at most before committing (aggressive)
  double creep_distance_m;  // m past the stop line
  double stop_margin_m;     // m before the stop line (conservative)
  double min_wait_s;        // s standing at the line before going (conservative)
  // Conservative: after min_wait_s + patience_s at the line without an acceptable gap it edges
  // forward like the aggressive driver (creep_speed to creep_distance_m past the line) and
  // then takes edge_gap_s / edge_gap_behind_s gaps, trusting braking traffic (0: never edges).
  double patience_s, edge_gap_s, edge_gap_behind_s;
  double clear_after_m;  // m into CW the gap check covers
  int key_interval_steps;

  static const Parameters<LeftTurnConfig>& parameters(bool aggressive);
  static LeftTurnConfig from_json(const nlohmann::json& config, bool aggressive);
  static std::string schema(bool aggressive);
};

class LeftTurnDemonstrator final : public DrivingDemonstrator {
 public:
  LeftTurnDemonstrator(const LeftTurnConfig& config, double step_seconds);
  std::string style() const override { return config_.aggressive ? "aggressive" : "conservative"; }
  void begin_episode(const Scene& scene) override;
  bool act(const void* obs, const Scene& scene, float* action) override;

  // For tools: what the driver is doing.
  std::string debug() const;

 private:
  enum class Phase { approach, wait, edge, go };
  LeftTurnConfig config_;
  Phase phase_ = Phase::approach;
  int waited_steps_ = 0;      // since the last stop
  int total_wait_steps_ = 0;  // over the episode (patience)
  bool edged_ = false;        // has edged over the line
  RoadSet clear_of_path_;     // roads whose traffic never crosses the ego's path (the scene's)
  Conflict last_conflict_;
};

}  // namespace priorlab::demonstrators
