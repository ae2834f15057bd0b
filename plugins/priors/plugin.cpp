// priors: the expert priors pi_E (gaussian, fixed_sigma, ensemble; paper Sec. III-C/D) and the
// behavioural-cloning agent bc that acts with the fitted prior.
#include "bc_agent.h"
#include "ensemble_prior.h"
#include "priorlab/abi.h"

namespace {

using priorlab::priors::EnsemblePrior;
using priorlab::priors::PriorRule;

priorlab::ComponentDescriptor prior_component(PriorRule rule, const char* description) {
  return {priorlab::ComponentKind::prior, priorlab::priors::to_string(rule), description,
          EnsemblePrior::schema(rule),
          [rule](const nlohmann::json& config, const priorlab::Context& context) {
            return priorlab::make_component<priorlab::Prior, EnsemblePrior>(rule, config, context);
          }};
}

const priorlab::LibraryDescriptor* describe() {
  static const priorlab::LibraryDescriptor descriptor{
      priorlab::kAbiVersion,
      "priors",
      "1.0.0",
      {prior_component(
           PriorRule::ensemble,
           "Deep ensemble of Gaussian policies, moment-matched: policy + model uncertainty (Sec. III-D)"),
       prior_component(PriorRule::gaussian,
                       "One Gaussian policy fitted by NLL: policy uncertainty (Sec. III-C)"),
       prior_component(PriorRule::fixed_sigma,
                       "One Gaussian policy's mean with a constant std: fixed uncertainty (Sec. VI-C)"),
       {priorlab::ComponentKind::agent, "bc",
        "Behavioural cloning: acts with the fitted prior's mean (Sec. V-D baseline)",
        priorlab::priors::BcAgent::schema(),
        [](const nlohmann::json& config, const priorlab::Context& context) {
          return priorlab::make_component<priorlab::Agent, priorlab::priors::BcAgent>(config, context);
        }}}};
  return &descriptor;
}

}  // namespace

PRIORLAB_PLUGIN(describe)
