// A scripted roundabout driver for env_sumo's `roundabout` (Sec. V-A: enter from the east,
// leave by the south exit after three quarters of a lap), pressing keys on a KeyboardDriver.
//
// - Entry: yields. It approaches at `approach_speed` and brakes to the entry line unless the
//   conflict predictor (driving.h, ring vehicles predicted round the ring) finds every ring
//   vehicle arriving at least `entry_gap_s` after the ego has merged (`merge_clear_m` into the
//   ring) and the ego `gap_behind_s` behind those that passed.
//   After `entry_patience_s` standing at the line without such a gap (the reference's ring
//   carries about 28 vehicles) it takes `entry_edge_gap_s` and counts ring vehicles seen braking
//   as yielding to it, as a human edging in does.
// - On the ring: moves to the inner lane (left key, held until the lane index changes) once
//   the inner lane has a gap: `lane_gap_m` plus `lane_gap_s` x closing speed each way, and the
//   ego is past the entry. Car following keeps the speed below that of a safe distance.
// - Exit: from `exit_prepare_m` before the south exit it asks for the outer lane (right key)
//   whenever the outer lane has a gap, as the paper's human returned to the exit lane. Both ring
//   lanes lead out in the reference's network, so when no gap came it leaves from the inner
//   lane: within `exit_slow_m` it slows to `exit_slow_speed` and crosses the outer lane only
//   when no outer-lane vehicle reaches the exit within `inner_exit_gap_s` of it (a queue
//   standing before the exit does not); after `exit_patience_s` standing there it takes
//   `exit_edge_gap_s` instead, as at the entry, and only a vehicle within 3 m of the crossing
//   (not 6 m) stops it. Then it leaves at cruise speed.
#pragma once

#include <nlohmann/json.hpp>

#include "driving.h"
#include "priorlab/parameters.h"

namespace priorlab::demonstrators {

// The roundabout driver's settings: the rows of RoundaboutConfig::parameters (roundabout.cpp)
// give each field its default, range and meaning.
struct RoundaboutConfig {
  double entry_gap_s, entry_patience_s, entry_edge_gap_s, gap_behind_s, merge_clear_m;
  double approach_speed, entry_speed, cruise;  // m/s
  double exit_guess_speed, exit_guess_m;
  double lane_gap_m, lane_gap_s;
  double exit_prepare_m, exit_slow_m, exit_slow_speed;
  double inner_exit_gap_s;
  // The exit's own patience: how long a driver waits at the entry says nothing about how long
  // it waits to cross the outer lane at its exit, so the two are separate settings.
  double exit_patience_s, exit_edge_gap_s;
  bool use_inner_lane;
  int key_interval_steps;

  static const Parameters<RoundaboutConfig>& parameters();
  static RoundaboutConfig from_json(const nlohmann::json& config);
  static std::string schema();
};

class RoundaboutDemonstrator final : public DrivingDemonstrator {
 public:
  RoundaboutDemonstrator(const RoundaboutConfig& config, double step_seconds);
  std::string style() const override { return "roundabout"; }
  void begin_episode(const Scene& scene) override;
  bool act(const void* obs, const Scene& scene, float* action) override;
  std::string debug() const;

 private:
  enum class Phase { approach, ring, exit };
  // Whether the lane at lateral offset target_d has room for the ego at arc length s.
  bool lane_gap_ok(const Scene& scene, const Path& path, double s_front, double target_d) const;
  // Whether an ego on the inner lane at arc length s may cross the outer lane at the exit.
  bool inner_exit_clear(const Scene& scene, const Path& path, double s, bool impatient) const;

  RoundaboutConfig config_;
  Phase phase_ = Phase::approach;
  Patience entry_patience_, exit_patience_;  // at the entry line; before an inner-lane exit
  Ring ring_;                                // the scene's ring
  double ring_exit_s_ = 0;                   // where the path leaves the ring (the scene's "ring_exit_s")
  Conflict last_conflict_;
};

}  // namespace priorlab::demonstrators
