#include "random_agent.h"

#include <fstream>
#include <sstream>
#include <stdexcept>

#include "priorlab/files.h"

namespace priorlab::basic {

const char* RandomAgent::schema() {
  return R"({"type": "object", "additionalProperties": false, "properties": {}})";
}

RandomAgent::RandomAgent(const nlohmann::json&, const Context& context)
    : action_dim_(context.env_spec ? context.env_spec->action_dim : 1), rng_(context.seed) {}

void RandomAgent::act(const void*, ActMode mode, float* action) {
  std::uniform_real_distribution<float> uniform(-1.0f, 1.0f);
  for (int i = 0; i < action_dim_; ++i) action[i] = mode == ActMode::deterministic ? 0.0f : uniform(rng_);
}

Metrics RandomAgent::observe(const Transition&) {
  ++transitions_;
  return {};
}

void RandomAgent::save(const std::string& dir) const {
  std::ostringstream out;
  out << transitions_ << "\n" << rng_ << "\n";
  priorlab::files::write_file(dir + "/random_agent.txt", out.str());
}

void RandomAgent::load(const std::string& dir) {
  std::ifstream in(dir + "/random_agent.txt");
  if (!in) throw std::runtime_error(dir + "/random_agent.txt: missing from the checkpoint");
  in >> transitions_ >> rng_;
  if (!in) throw std::runtime_error(dir + "/random_agent.txt: unreadable");
}

}  // namespace priorlab::basic
