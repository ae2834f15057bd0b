// The library's descriptor: its ABI version, name, version and components, each with its config
// schema and factory. The Boost.DLL entry point PRIORLAB_PLUGIN exports is the only symbol.
#include "action_l2.h"
#include "line_world.h"

namespace {

const priorlab::LibraryDescriptor* describe() {
  static const priorlab::LibraryDescriptor descriptor{
      priorlab::kAbiVersion,
      "sdk_example",
      "1.0.0",
      {{priorlab::ComponentKind::environment, "line_world",
        "a point reaching x = 1 on a line (an SDK example)", sdk_example::LineWorld::schema(),
        [](const nlohmann::json& c, const priorlab::Context& ctx) {
          return priorlab::make_component<priorlab::Environment, sdk_example::LineWorld>(c, ctx);
        }},
       {priorlab::ComponentKind::regulariser, "action_l2", "w |mu(s)|^2 in the actor loss (an SDK example)",
        sdk_example::ActionL2::schema(), [](const nlohmann::json& c, const priorlab::Context& ctx) {
          return priorlab::make_component<priorlab::Regulariser, sdk_example::ActionL2>(c, ctx);
        }}}};
  return &descriptor;
}

}  // namespace

PRIORLAB_PLUGIN(describe)
