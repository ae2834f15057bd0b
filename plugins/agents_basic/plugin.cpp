// agents_basic: agents without a network (the random baseline).
#include "random_agent.h"

namespace {

const priorlab::LibraryDescriptor* describe() {
  static const priorlab::LibraryDescriptor descriptor{
      priorlab::kAbiVersion,
      "agents_basic",
      "1.0.0",
      {{priorlab::ComponentKind::agent, "random", "Uniform random actions; zero when deterministic",
        priorlab::basic::RandomAgent::schema(),
        [](const nlohmann::json& config, const priorlab::Context& context) {
          return priorlab::make_component<priorlab::Agent, priorlab::basic::RandomAgent>(config, context);
        }}}};
  return &descriptor;
}

}  // namespace

PRIORLAB_PLUGIN(describe)
