#include "bc_agent.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "priorlab/files.h"

namespace priorlab::priors {

namespace {
// BC's sampling engine when it explores by sampling (fixed: changing it changes every result computed with
// it).
constexpr std::uint64_t sampling_stream(std::uint64_t seed) { return seed ^ 0xBC0A6E47ULL; }
}  // namespace
namespace fs = std::filesystem;

namespace {
constexpr const char* kMarker = "bc.json";
}

const Parameters<BcConfig>& BcConfig::parameters() {
  static const Parameters<BcConfig> table = [] {
    Parameters<BcConfig> p("bc");
    p.choice("explore", &BcConfig::explore, "mean", {"mean", "sample"},
             "Action when exploring (training stage): the prior's mean, as at test time, or a draw from the "
             "prior's Gaussian. Deterministic acting always uses the mean.");
    return p;
  }();
  return table;
}

std::string BcAgent::schema() {
  nlohmann::json s = BcConfig::parameters().schema("bc");
  // BC acts with the fitted prior, and draws random numbers only when it explores by sampling.
  s["x-priorlab-needs"] = {"prior"};
  s["x-priorlab-seeded"] = {{"properties", {{"explore", {{"const", "sample"}}}}}};
  return s.dump();
}

BcAgent::BcAgent(const nlohmann::json& config, const Context& context)
    : prior_(context.prior),
      action_dim_(0),
      sample_when_exploring_(BcConfig::parameters().bind(config).explore == "sample"),
      rng_(sampling_stream(context.seed)) {
  if (!prior_)
    throw std::runtime_error(
        "bc agent: no fitted prior (Context::prior is null); the manifest needs a prior stage whose output "
        "is "
        "this stage's 'prior' input");
  if (!context.env_spec)
    throw std::runtime_error("bc agent: no environment spec in the context (Context::env_spec is null)");
  action_dim_ = context.env_spec->action_dim;
  mean_.resize(action_dim_);
  std_.resize(action_dim_);
}

void BcAgent::act(const void* obs, ActMode mode, float* action) {
  prior_->query(obs, 1, mean_.data(), std_.data());
  const bool sample = mode == ActMode::explore && sample_when_exploring_;
  for (int d = 0; d < action_dim_; ++d) {
    float a = sample ? mean_[d] + std_[d] * normal_(rng_) : mean_[d];
    action[d] = std::clamp(a, -1.0f, 1.0f);
  }
}

Metrics BcAgent::observe(const Transition&) { return {}; }

void BcAgent::save(const std::string& dir) const {
  fs::create_directories(dir);
  std::ostringstream rng;
  rng << rng_;
  nlohmann::json marker = {{"agent", "bc"},
                           {"policy", "the fitted prior of the prior stage (not stored here)"},
                           {"rng", rng.str()}};
  priorlab::files::write_file((fs::path(dir) / kMarker).string(), marker.dump(2) + "\n");
}

void BcAgent::load(const std::string& dir) {
  const fs::path path = fs::path(dir) / kMarker;
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path.string() + ": no such file: " + dir + " is not a bc checkpoint");
  nlohmann::json marker;
  try {
    marker = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(path.string() + ": not valid JSON: " + e.what());
  }
  if (marker.value("agent", std::string()) != "bc")
    throw std::runtime_error(path.string() + ": not a bc checkpoint");
  std::istringstream rng(marker.value("rng", std::string()));
  if (!(rng >> rng_)) throw std::runtime_error(path.string() + ": unreadable rng state");
}

}  // namespace priorlab::priors
