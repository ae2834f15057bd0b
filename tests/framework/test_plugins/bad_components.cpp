// A plugin with one good component and three bad ones: a duplicate of env_classic's pendulum,
// a config schema that is not JSON, and a factory that throws when called.
#include <stdexcept>

#include "priorlab/abi.h"
#include "priorlab/agent.h"

namespace {
const priorlab::LibraryDescriptor* describe() {
  using priorlab::ComponentKind;
  auto never = [](const nlohmann::json&, const priorlab::Context&) -> std::shared_ptr<void> {
    return nullptr;
  };
  auto throws = [](const nlohmann::json&, const priorlab::Context&) -> std::shared_ptr<void> {
    throw std::runtime_error("factory exploded");
  };
  static const priorlab::LibraryDescriptor d{
      priorlab::kAbiVersion,
      "bad_components",
      "0.0.1",
      {{ComponentKind::environment, "pendulum", "a duplicate", "{}", never},
       {ComponentKind::agent, "bad_schema", "schema is not JSON", "{not json", never},
       {ComponentKind::agent, "throws_on_create", "factory throws", "{}", throws}}};
  return &d;
}
}  // namespace
PRIORLAB_PLUGIN(describe)
