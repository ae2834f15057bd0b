// The expert priors pi_E (paper Sec. III-C/D; docs/reference/paper.md, Expert prior).
//
// One class, three rules for turning M fitted policy networks into one diagonal Gaussian:
//   ensemble     M members (default 5), "policy + model uncertainty": each member's std gets
//                std_offset (0.1) added, then the mixture is moment-matched (mixture.h).
//   gaussian     the ensemble's first member alone, "policy uncertainty": (m_0, s_0 + std_offset).
//   fixed_sigma  the first member's mean with a constant std, "fixed uncertainty": (m_0, sigma).
// Every member is the plain GaussianPolicy of docs/reference/paper.md, Networks (torch_common:
// softplus std, no tanh), fitted by the NLL of Eq. (nll), 0.5 mean(log(s^2 + 1e-6) + (y - m)^2 /
// (s^2 + 1e-6)), with Adam.
// Member i is initialised from torch::manual_seed(member_seed(seed, i)) and visits the data in
// an order drawn from the same seed; the data (action noise, held-out demonstrations) depend on
// the seed only. So for one seed the gaussian and fixed_sigma priors' network is exactly the
// ensemble's member 0.
//
// Units: observations as the environment writes them (uint8 HWC stacks or float vectors); means
// and stds in the normalised action space [-1, 1] (raw = low + (a + 1) / 2 (high - low)).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "priorlab/abi.h"
#include "priorlab/demo_file.h"
#include "priorlab/parameters.h"
#include "priorlab/prior.h"

namespace priorlab::priors {

enum class PriorRule { gaussian, fixed_sigma, ensemble };
const char* to_string(PriorRule rule);

// The fit's settings: the rows of PriorConfig::parameters (ensemble_prior.cpp) give each field
// its default, range and meaning.
struct PriorConfig {
  int epochs = 0;
  double lr = 0;
  double adam_beta1 = 0;
  int batch_size = 0;
  double action_noise = 0;
  int demo_count = 0;
  double heldout_fraction = 0;
  double std_offset = 0;  // ensemble and gaussian
  double sigma = 0;       // fixed_sigma
  int members = 1;        // ensemble (1 for the others)
  std::string encoder_precision = "fp32";
  bool bf16 = false;  // encoder_precision bf16: the image encoder's matmuls in bf16 (opt-in)

  // The rule's declared parameters (key, field, default, range, description), from which its
  // schema, its binding and its README table come.
  static const Parameters<PriorConfig>& parameters(PriorRule rule);
  static PriorConfig from_json(PriorRule rule, const nlohmann::json& config);
};

class EnsemblePrior : public Prior {
 public:
  // JSON Schema (draft 7) of the component's config, with defaults.
  static std::string schema(PriorRule rule);
  // Seed of member i's initialisation and data order, from Context::seed.
  static std::uint64_t member_seed(std::uint64_t seed, int member);

  EnsemblePrior(PriorRule rule, const nlohmann::json& config, const Context& context);
  ~EnsemblePrior() override;

  // Writes prior_metrics.csv (epoch, member, train_nll, heldout_nll) into work_dir. With
  // Context::threads > 1 the members are fitted side by side, one thread each (every member's
  // arithmetic is its own, so each comes out bit for bit as it does alone).
  PriorFitReport fit(const std::string& demonstrations, const std::string& work_dir) override;
  void query(const void* obs, int n, float* mean, float* std) const override;
  // dir/prior.json (sidecar) and dir/member_<i>.pt (LibTorch archives).
  void save(const std::string& dir) const override;
  void load(const std::string& dir) override;

  // Member i alone, as it enters the mixture: (m_i, s_i + std_offset).
  void query_member(int member, const void* obs, int n, float* mean, float* std) const;
  int members() const { return members_; }
  int action_dim() const;
  PriorRule rule() const { return rule_; }

 private:
  struct Networks;  // LibTorch stays out of this header (plugin.cpp compiles without it)
  // The members' shared layout (observations, actions, device, precision) for a demonstration file.
  std::unique_ptr<Networks> networks_for(const std::string& demonstrations, const DemoFileInfo& fi) const;
  void require_networks(const char* what) const;
  void check_against_env(const std::string& where, const std::vector<std::int64_t>& shape, DType dtype,
                         int action_dim, const std::vector<float>& low, const std::vector<float>& high) const;
  void info(const std::string& message) const;

  PriorRule rule_;
  nlohmann::json config_json_;
  PriorConfig config_;
  int members_;
  std::uint64_t seed_;
  std::string device_;
  int threads_;
  Log* log_;
  const EnvSpec* env_spec_;
  std::unique_ptr<Networks> nets_;
  nlohmann::json fit_summary_;
};

}  // namespace priorlab::priors
