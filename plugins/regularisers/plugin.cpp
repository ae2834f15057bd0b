// regularisers: the three regularisers of the actor-critic (value_penalty, policy_constraint,
// entropy). The host casts each object to priorlab::Regulariser (priorlab/torch/regulariser.h).
#include "regularisers.h"

namespace {

using priorlab::ComponentKind;
using priorlab::Context;
using priorlab::Regulariser;
namespace r = priorlab::regularisers;

const priorlab::LibraryDescriptor* describe() {
  static const priorlab::LibraryDescriptor descriptor{
      priorlab::kAbiVersion,
      "regularisers",
      "1.0.0",
      {{ComponentKind::regulariser, "value_penalty",
        "alpha KL(pi || pi_E) in the V target and the actor loss", r::ValuePenalty::schema(),
        [](const nlohmann::json& c, const Context& ctx) {
          return priorlab::make_component<Regulariser, r::ValuePenalty>(c, ctx);
        }},
       {ComponentKind::regulariser, "policy_constraint",
        "KL(pi || pi_E) <= eps through a learned Lagrange multiplier", r::PolicyConstraint::schema(),
        [](const nlohmann::json& c, const Context& ctx) {
          return priorlab::make_component<Regulariser, r::PolicyConstraint>(c, ctx);
        }},
       {ComponentKind::regulariser, "entropy", "SAC's entropy bonus with automatic temperature",
        r::Entropy::schema(), [](const nlohmann::json& c, const Context& ctx) {
          return priorlab::make_component<Regulariser, r::Entropy>(c, ctx);
        }}}};
  return &descriptor;
}

}  // namespace

PRIORLAB_PLUGIN(describe)
