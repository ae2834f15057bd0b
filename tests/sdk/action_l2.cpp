#include "action_l2.h"

#include <fstream>
#include <stdexcept>

#include <torch/torch.h>

namespace sdk_example {

const char* ActionL2::schema() {
  return R"json({
  "$schema": "http://json-schema.org/draft-07/schema#",
  "type": "object", "additionalProperties": false,
  "properties": {
    "weight": {"type": "number", "minimum": 0, "default": 0.01, "description": "w of w * |mu(s)|^2"}
  }
})json";
}

ActionL2::ActionL2(const nlohmann::json& config, const priorlab::Context&)
    : weight_(config.at("weight").get<double>()) {}

priorlab::RegulariserTerms ActionL2::terms(const priorlab::PolicyBatch& batch) {
  priorlab::RegulariserTerms t;
  t.actor = weight_ * batch.mean.pow(2).sum(1);
  t.value = torch::zeros_like(t.actor);
  t.measure = t.actor.detach();
  return t;
}

priorlab::Metrics ActionL2::update(const priorlab::RegulariserTerms& terms) {
  ++updates_;
  return {{"action_l2", terms.measure.mean().item<double>()}};
}

void ActionL2::save(const std::string& dir) const {
  std::ofstream(dir + "/action_l2.txt") << updates_ << "\n";
}

void ActionL2::load(const std::string& dir) {
  std::ifstream in(dir + "/action_l2.txt");
  if (!(in >> updates_))
    throw std::runtime_error("action_l2: " + dir + "/action_l2.txt is missing or unreadable");
}

}  // namespace sdk_example
