#include "catalog.h"

#include <stdexcept>

#include "keyboard_demonstrator.h"
#include "left_turn.h"
#include "pendulum_swing_up.h"
#include "roundabout.h"

namespace priorlab::demonstrators {

std::vector<CatalogEntry> catalog() {
  return {
      {"left_turn_aggressive",
       "left_turn: creeps into the junction and takes short gaps; main-road traffic must yield (keyboard)",
       LeftTurnConfig::schema(true)},
      {"left_turn_conservative",
       "left_turn: stops before the conflict zone, waits for a long gap both ways, then turns (keyboard)",
       LeftTurnConfig::schema(false)},
      {"roundabout",
       "roundabout: yields on entry, inner lane on the ring, back out for the south exit (keyboard)",
       RoundaboutConfig::schema()},
      {"keyboard", "a person drives with the arrow keys in an OpenCV window; Esc gives up",
       KeyboardConfig::schema()},
      {"pendulum_swing_up", "pendulum: energy-pumping swing-up and PD balance (continuous torque)",
       PendulumSwingUpConfig::schema()},
  };
}

std::shared_ptr<Demonstrator> make_demonstrator(const std::string& name, const nlohmann::json& config,
                                                const Context& context) {
  if (name == "left_turn_aggressive")
    return std::make_shared<LeftTurnDemonstrator>(LeftTurnConfig::from_json(config, true),
                                                  step_seconds_of(context, "left_turn_aggressive"));
  if (name == "left_turn_conservative")
    return std::make_shared<LeftTurnDemonstrator>(LeftTurnConfig::from_json(config, false),
                                                  step_seconds_of(context, "left_turn_conservative"));
  if (name == "roundabout")
    return std::make_shared<RoundaboutDemonstrator>(RoundaboutConfig::from_json(config),
                                                    step_seconds_of(context, "roundabout"));
  if (name == "keyboard")
    return std::make_shared<KeyboardDemonstrator>(KeyboardConfig::from_json(config), context);
  if (name == "pendulum_swing_up")
    return std::make_shared<PendulumSwingUp>(PendulumSwingUpConfig::from_json(config));
  throw std::runtime_error("demonstrators: unknown demonstrator '" + name + "'");
}

std::string debug_state(const Demonstrator& demonstrator) {
  if (auto* l = dynamic_cast<const LeftTurnDemonstrator*>(&demonstrator)) return l->debug();
  if (auto* r = dynamic_cast<const RoundaboutDemonstrator*>(&demonstrator)) return r->debug();
  return "";
}

}  // namespace priorlab::demonstrators
