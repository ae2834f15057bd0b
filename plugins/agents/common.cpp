#include "common.h"

#include <ATen/CPUGeneratorImpl.h>

#include "priorlab/torch/archive_file.h"
#include "priorlab/torch/fused_adam.h"

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace priorlab::agents {

namespace {
// The agents' torch sampling generator beside the std:: engine seeded with Context::seed itself
// (fixed: changing it changes every result computed with it).
constexpr std::uint64_t torch_sampling_stream(std::uint64_t seed) { return seed ^ 0x9e3779b97f4a7c15ULL; }
}  // namespace

std::unique_ptr<torch::optim::Adam> make_adam(const std::vector<torch::Tensor>& params, double lr,
                                              double beta1, const std::string& name) {
  return std::make_unique<nn::FusedAdam>(params, nn::keras_adam(lr, beta1), name);
}

void save_policy_file(const std::string& dir, const torch::nn::Module& policy) {
  std::filesystem::create_directories(dir);
  torch::serialize::OutputArchive archive;
  save_module(archive, "policy", policy);
  priorlab::nn::save_archive_file(archive, dir + "/policy.pt");
}

void load_policy_file(const std::string& dir, torch::nn::Module& policy, const torch::Device& device) {
  torch::serialize::InputArchive archive;
  archive.load_from(dir + "/policy.pt", device);
  load_module(archive, "policy", policy);
}

void clear_grads(torch::optim::Optimizer& optimiser) {
  for (auto& group : optimiser.param_groups())
    for (auto& p : group.params()) p.mutable_grad() = torch::Tensor();
}

RandomStreams::RandomStreams(std::uint64_t seed)
    : std_rng(seed), torch_gen(at::make_generator<at::CPUGeneratorImpl>(torch_sampling_stream(seed))) {}

void RandomStreams::normal_(torch::Tensor& cpu) {
  // No lock here: ATen's normal_ kernel takes the generator's (non-recursive) mutex itself for
  // tensors of 16 or more elements; locking it first deadlocked the first batched update.
  cpu.normal_(0.0, 1.0, torch_gen);
}

nlohmann::json RandomStreams::save_std() const {
  std::ostringstream out;
  out << std_rng;
  return out.str();
}

void RandomStreams::load_std(const nlohmann::json& j) {
  std::istringstream in(j.get<std::string>());
  in >> std_rng;
  if (!in) throw std::runtime_error("checkpoint: unreadable std RNG state");
}

void RandomStreams::save_torch(torch::serialize::OutputArchive& archive) const {
  archive.write("torch_generator", torch_gen.get_state());
}

void RandomStreams::load_torch(torch::serialize::InputArchive& archive) {
  torch::Tensor state;
  archive.read("torch_generator", state);
  torch_gen.set_state(state.cpu());
}

torch::Device device_of(const Context& context) {
  torch::Device device(context.device.empty() ? std::string("cpu") : context.device);
  if (device.is_cuda() && !torch::cuda::is_available())
    throw std::runtime_error("device '" + context.device +
                             "' asked for, but this LibTorch build sees no CUDA device");
  return device;
}

void write_json(const std::string& file, const nlohmann::json& j) {
  priorlab::files::write_file(file, j.dump(1) + "\n");
}

nlohmann::json read_json(const std::string& file) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error(file + ": missing from the checkpoint");
  return nlohmann::json::parse(in);
}

void save_module(torch::serialize::OutputArchive& archive, const std::string& name,
                 const torch::nn::Module& m) {
  torch::serialize::OutputArchive sub;
  m.save(sub);
  archive.write(name, sub);
}

void load_module(torch::serialize::InputArchive& archive, const std::string& name, torch::nn::Module& m) {
  torch::serialize::InputArchive sub;
  archive.read(name, sub);
  m.load(sub);
}

void save_optimiser(torch::serialize::OutputArchive& archive, const std::string& name,
                    const torch::optim::Optimizer& o) {
  torch::serialize::OutputArchive sub;
  o.save(sub);
  archive.write(name, sub);
}

void load_optimiser(torch::serialize::InputArchive& archive, const std::string& name,
                    torch::optim::Optimizer& o) {
  torch::serialize::InputArchive sub;
  archive.read(name, sub);
  o.load(sub);
}

void NamedState::save(torch::serialize::OutputArchive& archive) const {
  for (const auto& [name, m] : modules) save_module(archive, name, *m);
  for (const auto& [name, o] : optimisers) save_optimiser(archive, name, *o);
}

void NamedState::load(torch::serialize::InputArchive& archive) const {
  for (const auto& [name, m] : modules) load_module(archive, name, *m);
  for (const auto& [name, o] : optimisers) load_optimiser(archive, name, *o);
}

}  // namespace priorlab::agents
