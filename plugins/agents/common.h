// Pieces every learning agent here shares: Adam as the reference code configures it, the agent's
// own random streams (std for warm-up and sampling indices, a torch generator for policy noise,
// so that nothing else in the process can shift an agent's sequence), and checkpoint helpers.
#pragma once

#include <map>
#include <memory>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include <torch/torch.h>
#include <nlohmann/json.hpp>

#include "priorlab/abi.h"
#include "priorlab/agent.h"

namespace priorlab::agents {

// The reference's Adam (Keras defaults) as the fused optimiser; `name` names the network in the
// error of a step that turns it non-finite.
std::unique_ptr<torch::optim::Adam> make_adam(const std::vector<torch::Tensor>& params, double lr,
                                              double beta1, const std::string& name);

// zero_grad that leaves no gradient at all rather than zeros: backward then hands its gradient
// tensors over instead of adding them into zeroed ones (two passes over every parameter saved).
// Only for parameters that every backward reaches: Adam skips one without a gradient, where
// zero_grad would have stepped it with a zero gradient.
void clear_grads(torch::optim::Optimizer& optimiser);

// Random streams of one agent, saved and restored bit for bit.
struct RandomStreams {
  explicit RandomStreams(std::uint64_t seed);
  std::mt19937_64 std_rng;
  at::Generator torch_gen;
  // N(0, 1) into a CPU tensor in place.
  void normal_(torch::Tensor& cpu);
  nlohmann::json save_std() const;
  void load_std(const nlohmann::json& j);
  void save_torch(torch::serialize::OutputArchive& archive) const;
  void load_torch(torch::serialize::InputArchive& archive);
};

torch::Device device_of(const Context& context);

// The wall time of one part of an agent's work, summed until the train stage reads it
// (Agent::profile, updates.csv's time split), by priorlab::add_wall_time.
class PartClock {
 public:
  template <class F>
  decltype(auto) time(F&& f) {
    return add_wall_time(seconds_, std::forward<F>(f));
  }
  double seconds() const { return seconds_; }
  void reset() { seconds_ = 0; }

 private:
  double seconds_ = 0;
};

void write_json(const std::string& file, const nlohmann::json& j);
nlohmann::json read_json(const std::string& file);

// Module and optimiser into a sub-archive of `archive` under `name`.
void save_module(torch::serialize::OutputArchive& archive, const std::string& name,
                 const torch::nn::Module& m);
void load_module(torch::serialize::InputArchive& archive, const std::string& name, torch::nn::Module& m);
// Agent::save_policy / load_policy for agents whose acting is one policy network: dir/policy.pt.
void save_policy_file(const std::string& dir, const torch::nn::Module& policy);
void load_policy_file(const std::string& dir, torch::nn::Module& policy, const torch::Device& device);
void save_optimiser(torch::serialize::OutputArchive& archive, const std::string& name,
                    const torch::optim::Optimizer& o);
void load_optimiser(torch::serialize::InputArchive& archive, const std::string& name,
                    torch::optim::Optimizer& o);

// An agent's networks and optimisers by the names its networks.pt files them under: save() and
// load() walk this one table, so that what is saved and what is loaded cannot drift apart.
struct NamedState {
  std::vector<std::pair<const char*, torch::nn::Module*>> modules;
  std::vector<std::pair<const char*, torch::optim::Optimizer*>> optimisers;
  void save(torch::serialize::OutputArchive& archive) const;
  void load(torch::serialize::InputArchive& archive) const;
};

}  // namespace priorlab::agents
