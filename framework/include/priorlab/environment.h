// The environment interface: a task an agent acts in (EnvPool's shape: one spec drives the
// observation and action shapes; the host owns fixed-size observation buffers and the
// environment writes into them, so a step copies each frame once and allocates nothing).
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "priorlab/user_error.h"

namespace priorlab {

enum class DType { uint8, float32 };

inline std::size_t dtype_size(DType type) { return type == DType::uint8 ? 1 : 4; }
inline const char* to_string(DType type) { return type == DType::uint8 ? "uint8" : "float32"; }

struct EnvSpec {
  std::string name;
  std::vector<std::int64_t> obs_shape;  // e.g. {80, 80, 9} (HWC) or {3}
  DType obs_dtype = DType::float32;
  int action_dim = 1;
  // Agents act in [-1, 1]^action_dim; the environment maps that affinely to its own units,
  // raw = low + (a + 1) / 2 * (high - low). Demonstrations are stored in raw units (e.g. target
  // speed in m/s). Empty: raw units are [-1, 1].
  std::vector<float> action_low, action_high;
  std::vector<std::string> action_names;  // e.g. {"target_speed_mps", "lane_change"}
  int max_episode_steps = 0;              // time cap; reaching it is a truncation
  double step_seconds = 0.0;              // simulated time per step (0 when meaningless)
  int train_flows = 0;                    // number of distinct training conditions (0: continuous seeds)
  int test_flows = 0;

  std::size_t obs_elements() const {
    std::size_t n = 1;
    for (auto d : obs_shape) n *= static_cast<std::size_t>(d);
    return n;
  }
  std::size_t obs_bytes() const { return obs_elements() * dtype_size(obs_dtype); }
};

enum class Split { train, test };
inline const char* to_string(Split split) { return split == Split::train ? "train" : "test"; }

struct ResetOptions {
  std::uint64_t seed = 0;
  Split split = Split::train;
  int flow = -1;  // a given flow index within the split; -1: chosen from the seed
};

// Why an episode ended. `timeout` is the time cap and comes with truncated = true.
enum class Outcome { running, success, collision, off_road, timeout };
inline const char* to_string(Outcome outcome) {
  switch (outcome) {
    case Outcome::running:
      return "running";
    case Outcome::success:
      return "success";
    case Outcome::collision:
      return "collision";
    case Outcome::off_road:
      return "off_road";
    case Outcome::timeout:
      return "timeout";
  }
  return "unknown";
}

// Per-step vehicle dynamics of the controlled vehicle (SI units) for the paper's Fig. 5.
struct Dynamics {
  bool valid = false;
  double speed = 0;      // m/s
  double accel = 0;      // m/s^2
  double jerk = 0;       // m/s^3
  double yaw_rate = 0;   // rad/s
  double curvature = 0;  // 1/m
};

struct StepResult {
  double reward = 0;
  bool terminated = false;  // a true end of the MDP: no bootstrapping past it
  bool truncated = false;   // cut off (time cap): bootstrapped
  Outcome outcome = Outcome::running;
  Dynamics dynamics;
  bool done() const { return terminated || truncated; }
};

// What a demonstrator may see that an agent never does: the whole scene.
struct VehicleState {
  std::string id;
  double x = 0, y = 0;  // m, world frame
  double heading = 0;   // rad, counter-clockwise from +x
  double speed = 0;     // m/s
  double length = 0, width = 0;
  std::string lane;  // lane id ("" when unknown)
  int lane_index = -1;
  std::string road;  // edge id
};

struct Scene {
  double time = 0;  // s since the ego entered
  VehicleState ego;
  std::vector<VehicleState> others;
  std::vector<double> state;  // generic tasks (pendulum): the true state vector
  // The task's own part of the scene, which its environment publishes for the demonstrators
  // written for it; the host reads none of it. Numbers, lists of numbers and lists of names by
  // key, each environment's README naming its keys (env_sumo: the ego's route and its path as a
  // polyline with its stop line and merge point, the roads by role, the ego's acceleration
  // limits, its distances to the conflict zone and the goal, the last target speed).
  std::map<std::string, double> facts;
  std::map<std::string, std::vector<double>> lists;  // a path as x0, y0, x1, y1, ...
  std::map<std::string, std::vector<std::string>> names;

  // A fact the reader needs, or UserError naming the reader and the key.
  double fact(const std::string& key, const std::string& reader) const {
    auto it = facts.find(key);
    if (it == facts.end())
      throw UserError(reader + ": the environment's scene has no fact \"" + key + "\" (Scene::facts)");
    return it->second;
  }
  const std::vector<double>& list(const std::string& key, const std::string& reader) const {
    auto it = lists.find(key);
    if (it == lists.end())
      throw UserError(reader + ": the environment's scene has no list \"" + key + "\" (Scene::lists)");
    return it->second;
  }
  const std::vector<std::string>& names_of(const std::string& key, const std::string& reader) const {
    auto it = names.find(key);
    if (it == names.end())
      throw UserError(reader + ": the environment's scene has no names \"" + key + "\" (Scene::names)");
    return it->second;
  }
};

class Environment {
 public:
  virtual ~Environment() = default;
  virtual const EnvSpec& spec() const = 0;
  // Starts an episode and writes the first observation into obs (spec().obs_bytes() bytes).
  virtual void reset(const ResetOptions& options, void* obs) = 0;
  // Applies an action in [-1, 1]^action_dim and writes the next observation into obs.
  virtual StepResult step(const float* action, void* obs) = 0;
  // The privileged scene after the last reset or step.
  virtual const Scene& scene() const = 0;
  virtual void close() {}

  // Capabilities a task may offer (not required of every task, hence not pure):
  // a wider top view for people, as width x height RGB bytes; false when the task has none.
  virtual bool render_top_view(int width, int height, std::uint8_t* rgb) const {
    (void)width, (void)height, (void)rgb;
    return false;
  }
  // Where step time went since the last reset_profile(), in microseconds per step, e.g.
  // {"sumo_step_us": 80, "render_us": 60}. `priorlab bench env` prints these beside steps/s.
  virtual std::map<std::string, double> profile() const { return {}; }
  virtual void reset_profile() {}
};

}  // namespace priorlab
