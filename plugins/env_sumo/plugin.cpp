// The env_sumo plugin library: environments `left_turn` and `roundabout` (see src/sumo_env.h).
#include "priorlab/abi.h"
#include "sumo_env.h"

namespace {

priorlab::ComponentDescriptor describe_scenario(const std::string& name, const std::string& description) {
  using namespace priorlab;
  const env_sumo::Scenario* scenario = env_sumo::find_scenario(name);
  ComponentDescriptor d;
  d.kind = ComponentKind::environment;
  d.name = name;
  d.description = description;
  d.config_schema = env_sumo::config_schema(*scenario);
  d.factory = [name](const nlohmann::json& config, const Context& context) {
    return make_component<Environment, env_sumo::SumoEnv>(name, config, context);
  };
  return d;
}

const priorlab::LibraryDescriptor* describe() {
  static const priorlab::LibraryDescriptor descriptor{
      priorlab::kAbiVersion,
      "env_sumo",
      "0.1.0",
      {describe_scenario("left_turn", "SUMO unprotected left turn at a priority junction, 80x80x9 BEV"),
       describe_scenario("roundabout", "SUMO two-lane roundabout, enter east, exit south, 80x80x9 BEV")}};
  return &descriptor;
}

}  // namespace

PRIORLAB_PLUGIN(describe)
