// env_classic: classic-control tasks for learning sanity checks (Gymnasium's pendulum).
#include "pendulum.h"
#include "priorlab/abi.h"

namespace {

const priorlab::LibraryDescriptor* describe() {
  static const priorlab::LibraryDescriptor descriptor{
      priorlab::kAbiVersion,
      "env_classic",
      "1.0.0",
      {{priorlab::ComponentKind::environment, "pendulum",
        "Gymnasium Pendulum-v1: swing up and balance, 200-step episodes",
        priorlab::classic::Pendulum::schema(), [](const nlohmann::json& config, const priorlab::Context&) {
          return priorlab::make_component<priorlab::Environment, priorlab::classic::Pendulum>(config);
        }}}};
  return &descriptor;
}

}  // namespace

PRIORLAB_PLUGIN(describe)
