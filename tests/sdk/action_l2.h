// action_l2: a regulariser that pulls the policy's mean action towards 0 with weight w:
// actor term w * |mu(s)|^2, no V-target term, no prior. A third-party regulariser of the
// actor-critic: the interface of priorlab/torch/regulariser.h, state saved with the agent.
#pragma once

#include <nlohmann/json.hpp>

#include "priorlab/abi.h"
#include "priorlab/torch/regulariser.h"

namespace sdk_example {

class ActionL2 : public priorlab::Regulariser {
 public:
  static const char* schema();
  ActionL2(const nlohmann::json& config, const priorlab::Context& context);
  bool squashed_policy() const override { return false; }
  bool needs_prior() const override { return false; }
  priorlab::RegulariserTerms terms(const priorlab::PolicyBatch& batch) override;
  priorlab::Metrics update(const priorlab::RegulariserTerms& terms) override;
  void save(const std::string& dir) const override;
  void load(const std::string& dir) override;

 private:
  double weight_;
  long updates_ = 0;  // its only state, saved and loaded so that a resumed run continues it
};

}  // namespace sdk_example
