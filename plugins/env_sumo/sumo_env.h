// SumoEnv: the paper's urban driving tasks (Sec. V-A: unprotected left turn, roundabout) on
// SUMO through libsumo, in process. One step is 0.1 s of simulated time.
//
// Action (Sec. III-C): a0 in [-1, 1] -> target speed (a0 + 1) * 5 m/s in [0, 10]; a1 -> lane
// change: a1 < -1/3 to the left, a1 > 1/3 to the right, else keep the lane. A lane change is
// started only once the same command has been held for `lane_change_hold_steps` consecutive
// steps. SUMO's own lane following with the ego's accel/decel limits (2.6 / 4.5 m/s^2) tracks
// the target speed; the ego ignores right of way and safe gaps, so it can collide.
// Observation (Sec. III-B): 80 x 80 x 9 uint8, three RGB bird's-eye frames, oldest first (HWC).
// Reward (Sec. IV/V): "sparse" +1 goal, -1 collision or off-road, 0 otherwise; "shaped" adds
// 0.001 x speed (m/s) per step (the r' of the SAC/PPO/GAIL baselines).
// Episodes end in success (goal reached), collision, off_road (the ego left the road network,
// or drove to the end of a lane that does not lead along its route: it would have had to leave
// its route there) or the time cap (40 s / 60 s), which is a truncation.
// Traffic (config "traffic"): "reference", the reference's population (docs/reference/paper.md,
// Traffic population): every (route, driver type) released at t = 0 and periodically, and every
// vehicle that arrives re-inserted at the start of its route (SMARTS's endless traffic), so
// the population never drains; or "bernoulli", light random flows without re-insertion.
// The ego changes lanes only when the policy says so: SUMO's own lane changes are off for it.
//
// libsumo holds one simulation per process: several SumoEnv objects may exist, but only the
// one reset last may step.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "bev.h"
#include "judge.h"
#include "priorlab/abi.h"
#include "priorlab/environment.h"
#include "priorlab/parameters.h"
#include "scenario.h"

namespace priorlab::env_sumo {

// A scenario's config: its fields, their defaults, ranges and meanings are the rows of
// SumoEnvConfig::parameters (sumo_env.cpp), from which the schema and the binding come.
struct SumoEnvConfig {
  std::string reward;   // "sparse" | "shaped"
  std::string traffic;  // "reference" (endless, heavy) | "bernoulli" (light)
  double warmup_s = 0, time_limit_s = 0;
  double traffic_scale = 0;  // SUMO --scale of the route file; 0: no traffic at all
  bool gui = false;
  double gui_delay_ms = 0;
  std::string data_dir;  // "": the build's generated data
  int lane_change_hold_steps = 0;
  double lane_change_duration_s = 0;          // the ego's lane change takes this long (its maxSpeedLat)
  double traffic_lane_change_duration_s = 0;  // SUMO --lanechange.duration (SMARTS's 3 s)
  bool box_collision_check = false;
  std::string vehicle_boxes;  // "smarts" | "sumo"

  // The scenario's parameter table (its warm-up and time cap are the scenario's defaults).
  static Parameters<SumoEnvConfig> parameters(const Scenario& scenario);
  // A config block of the scenario read through its table; throws UserError naming the key.
  static SumoEnvConfig from_json(const std::string& scenario, const nlohmann::json& config);
};

// The JSON Schema (draft 7) of a scenario's config, defaults included.
std::string config_schema(const Scenario& scenario);
// The folder the build generated the networks and flows into.
std::string default_data_dir();

class SumoEnv final : public Environment {
 public:
  // Throws std::runtime_error (one line) for an unknown scenario or missing SUMO files.
  SumoEnv(const std::string& scenario, const SumoEnvConfig& config, const Context& context = {});
  SumoEnv(const std::string& scenario, const nlohmann::json& config, const Context& context = {})
      : SumoEnv(scenario, SumoEnvConfig::from_json(scenario, config), context) {}
  ~SumoEnv() override;

  const EnvSpec& spec() const override { return spec_; }
  void reset(const ResetOptions& options, void* obs) override;
  StepResult step(const float* action, void* obs) override;
  const Scene& scene() const override { return scene_; }
  void close() override;
  bool render_top_view(int width, int height, std::uint8_t* rgb) const override;
  std::map<std::string, double> profile() const override;
  void reset_profile() override;

  // For tests and tools: a vehicle standing still at `pos` m along lane `lane`, inserted (as
  // SUMO does) during the next step.
  void add_standing_vehicle(const std::string& id, const std::string& lane, double pos);
  const Scenario& scenario() const { return *scenario_; }
  int flow_index() const { return flow_; }
  // The newest BEV frame (80 x 80 RGB).
  const cv::Mat& last_frame() const { return frames_[newest_]; }
  // Traffic vehicles re-inserted at their route's start since the last reset.
  long reinserted() const { return reinserted_; }

 private:
  struct Tracked {
    std::string id;
    double length = 5, width = 1.8;  // the box (see vehicle_boxes)
  };
  bool smarts_boxes() const { return config_.vehicle_boxes == "smarts"; }

  void load_simulation(const ResetOptions& options);
  void define_ego_type();
  // Inserts the ego at its start after the warm-up, clearing its spot; throws if SUMO will not.
  void insert_ego();
  // A step in its parts (step() calls them in this order): the policy's action as SUMO commands;
  // SUMO's step (advance, traffic.cpp); whether the ego collided; the facts judge() rules on;
  // the ego's dynamics.
  void apply_action(const float* action);
  bool ego_collided() const;
  StepFacts step_facts(bool collided) const;
  Dynamics step_dynamics();
  // One SUMO step with the population's bookkeeping (traffic.cpp): arrived traffic re-inserted
  // at the start of its route (reference population), looping routes extended, cleared vehicles
  // re-entered.
  void advance();
  void reinsert(const std::string& id, const std::string& route, const std::string& type);
  void find_dead_end_lanes();
  void read_road_geometry();
  void refresh_vehicle_list();
  void read_state();
  void render_frame();
  void write_observation(void* obs) const;
  void require_active() const;

  const Scenario* scenario_;
  SumoEnvConfig config_;
  Context context_;
  EnvSpec spec_;
  std::string data_dir_, net_file_;
  double warmup_s_ = 0;

  // Geometry and drawing.
  bool geometry_ready_ = false;
  RoadGeometry roads_;
  BevRenderer bev_;
  std::array<cv::Mat, 3> frames_;
  int newest_ = 0;

  // Vehicles: the ids seen in SUMO (refreshed only when vehicles depart or arrive).
  std::vector<Tracked> tracked_;
  bool ego_present_ = false;
  bool ego_arrived_ = false;  // SUMO took the ego out at its route's end

  // The population: what re-inserts each departed traffic vehicle (its route and type), the
  // vehicles cleared for the ego's entry (re-entered after the next step), per route the edges
  // that lead from its last edge back to its first (empty: not a loop), the vehicles on loops.
  struct Release {
    std::string id, route, type;
  };
  bool endless_ = true;
  std::map<std::string, std::pair<std::string, std::string>> traffic_;
  std::vector<Release> pending_;
  std::map<std::string, std::vector<std::string>> loop_back_;
  std::map<std::string, int> first_edge_lanes_;
  std::vector<std::string> looping_;
  std::vector<std::string> standing_;  // test vehicles: never re-inserted
  std::uint64_t traffic_rng_ = 0;
  long reinserted_ = 0;

  // Lanes of the ego's route that do not lead to its next edge, with their lengths.
  std::map<std::string, double> dead_end_lanes_;
  std::vector<Box> other_boxes_;
  Box ego_box_;
  Scene scene_;

  // Episode.
  int flow_ = -1;
  int steps_ = 0;
  bool done_ = true;
  double ego_t0_ = 0;
  double route_s0_ = 0, conflict_s_ = 0, goal_s_ = 0, ego_lane_pos_ = 0, ego_odometer_ = 0;
  int ego_lane_count_ = 1;
  double target_speed_ = 0;
  int lane_command_ = 0, lane_held_ = 0;
  double prev_speed_ = 0, prev_accel_ = 0, prev_heading_ = 0, accel_ = 0;

  // Profile (microseconds summed over profiled steps; traffic vehicles in the network).
  // sumo_us_: SUMO's own simulationStep; render_us_: the BEV and the observation's copy.
  double sumo_us_ = 0, render_us_ = 0, vehicles_sum_ = 0, last_sumo_us_ = 0;
  long profiled_steps_ = 0, vehicles_max_ = 0;
};

}  // namespace priorlab::env_sumo
