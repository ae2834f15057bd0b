// keyboard: a person drives through the paper's keyboard interface (Sec. V-B) in an OpenCV
// highgui window: the agent's bird's-eye view (the newest 3 channels of the observation) beside
// a top view of the scene drawn from the privileged Scene (route, vehicles), with the target
// speed and the held lane request. Arrow keys: up/down target speed +/- 2 m/s, left/right
// request a lane change (held until the lane index changes); Esc or q gives up (act returns
// false, the episode is discarded). Every step waits `slowdown` x the step time for a key
// (1.0: real time, 2.0: half speed). The key logic is KeyboardDriver's (tested without a window).
#pragma once

#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "keyboard_driver.h"
#include "priorlab/abi.h"
#include "priorlab/demonstrator.h"
#include "priorlab/parameters.h"

namespace priorlab::demonstrators {

// The person's window: the rows of KeyboardConfig::parameters give each setting its default,
// range and meaning. The step it paces itself by is the environment's (EnvSpec::step_seconds).
struct KeyboardConfig {
  double slowdown;
  int window_px;
  static const Parameters<KeyboardConfig>& parameters();
  static KeyboardConfig from_json(const nlohmann::json& config);
  static std::string schema();
};

// OpenCV waitKeyEx codes (GTK and Qt back ends) -> keys; Key::none for anything else.
Key key_from_code(int code);
bool is_give_up_code(int code);

class KeyboardDemonstrator final : public Demonstrator {
 public:
  KeyboardDemonstrator(const KeyboardConfig& config, const Context& context);
  ~KeyboardDemonstrator() override;
  std::string style() const override { return "human"; }
  void begin_episode(const Scene& scene) override;
  bool act(const void* obs, const Scene& scene, float* action) override;

 private:
  void show(const void* obs, const Scene& scene);

  KeyboardConfig config_;
  double step_seconds_;  // the environment's step: a real-time step takes this long
  KeyboardDriver driver_;
  int obs_h_ = 80, obs_w_ = 80, obs_c_ = 9;
  bool window_open_ = false;
};

}  // namespace priorlab::demonstrators
