// A scripted roundabout driver for env_sumo's `roundabout` (Sec. V-A: enter from the east,
// leave by the south exit after three quarters of a lap), pressing keys on a KeyboardDriver.
//
// - Entry: yields. It approaches at `approach_speed` and brakes to the entry line unless the
//   conflict predictor (driving.h, ring vehicles predicted round the ring) finds every ring
//   vehicle arriving at least `entry_gap_s` after the ego has merged (`merge_clear_m` into the
//   ring) and the ego `gap_behind_s` behind those that passed.
// - On the ring: moves to the inner lane (left key, held until the lane index changes) once
//   the inner lane has a gap: `lane_gap_m` plus `lane_gap_s` x closing speed each way, and the
//   ego is past the entry. Car following keeps the speed below that of a safe distance.
// - Exit: from `exit_prepare_m` before the south exit it asks for the outer lane (right key)
//   when the outer lane has a gap; within `exit_slow_m` it slows down to let outer traffic by
//   and drops in behind it. Then it leaves at cruise speed.
#pragma once

#include <nlohmann/json.hpp>

#include "driving.h"

namespace priorlab::demonstrators {

struct RoundaboutConfig {
  double entry_gap_s = 1.5;
  double gap_behind_s = 0.5;
  double merge_clear_m = 8.0;
  double approach_speed = 6.0;
  double entry_speed = 8.0;
  double cruise = 10.0;
  double exit_guess_speed = 9.0;
  double exit_guess_m = 30.0;
  double lane_gap_m = 6.0;
  double lane_gap_s = 2.5;
  double exit_prepare_m = 140.0;
  double exit_slow_m = 100.0;
  bool use_inner_lane = true;
  int key_interval_steps = 3;

  static RoundaboutConfig from_json(const nlohmann::json& config);
  static std::string schema();
};

class RoundaboutDemonstrator final : public DrivingDemonstrator {
 public:
  explicit RoundaboutDemonstrator(const RoundaboutConfig& config);
  std::string style() const override { return "roundabout"; }
  void begin_episode(const Scene& scene) override;
  bool act(const void* obs, const Scene& scene, float* action) override;
  std::string debug() const;

 private:
  enum class Phase { approach, ring, exit };
  // Whether the lane at lateral offset target_d has room for the ego at arc length s.
  bool lane_gap_ok(const Scene& scene, const Path& path, double s_front, double target_d) const;

  RoundaboutConfig config_;
  Phase phase_ = Phase::approach;
  Conflict last_conflict_;
};

}  // namespace priorlab::demonstrators
