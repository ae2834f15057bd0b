#include "ensemble_prior.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <numeric>
#include <optional>
#include <random>
#include <sstream>
#include <stdexcept>
#include <thread>

#include <torch/torch.h>

#include "mixture.h"
#include "priorlab/files.h"
#include "priorlab/seeds.h"
#include "priorlab/torch/demo_dataset.h"
#include "priorlab/torch/fused_adam.h"
#include "priorlab/torch/gaussian.h"
#include "priorlab/torch/networks.h"
#include "priorlab/torch/observations.h"
#include "priorlab/torch/onednn_encoder.h"
#include "priorlab/torch/task_pair.h"
#include "priorlab/torch/threads.h"

namespace priorlab::priors {

namespace {
// Member m's initialisation and the order it sees the data in, from the prior's Context::seed
// (fixed: changing it changes every result computed with it).
constexpr std::uint64_t member_stream(std::uint64_t seed, int member) {
  return splitmix64(splitmix64(seed) + 0x632BE59BD9B4E019ULL * static_cast<std::uint64_t>(member + 1));
}
constexpr std::uint64_t data_order_stream(std::uint64_t seed, int member) {
  return member_stream(seed, member) ^ 0xD47A0DE5ULL;
}
}  // namespace
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr const char* kSidecar = "prior.json";
constexpr const char* kFormat = "priorlab.prior";
constexpr int kFormatVersion = 1;
constexpr std::int64_t kQueryChunk = 512;  // frames per forward pass in query and evaluation

std::string shape_text(const std::vector<std::int64_t>& shape) {
  std::string s = "[";
  for (std::size_t i = 0; i < shape.size(); ++i) s += (i ? "," : "") + std::to_string(shape[i]);
  return s + "]";
}

}  // namespace

const char* to_string(PriorRule rule) {
  switch (rule) {
    case PriorRule::gaussian:
      return "gaussian";
    case PriorRule::fixed_sigma:
      return "fixed_sigma";
    case PriorRule::ensemble:
      return "ensemble";
  }
  return "unknown";
}

namespace {

// One rule's table: the rows every rule has, then the rule's own.
Parameters<PriorConfig> prior_parameters(PriorRule rule) {
  using C = PriorConfig;
  Parameters<C> p(to_string(rule));
  p.integer("epochs", &C::epochs, 100, Range::at_least(1),
            "Passes over the training demonstrations per member.");
  p.number("lr", &C::lr, 3e-4, Range::above(0), "Adam learning rate (LibTorch's default would be 1e-3).");
  p.number("adam_beta1", &C::adam_beta1, 0.9, Range::at_least_below(0, 1),
           "Adam beta1; Keras' 0.9 as in the reference code (beta2 0.999, epsilon 1e-7).");
  p.integer("batch_size", &C::batch_size, 32, Range::at_least(1), "Minibatch size (frames).");
  p.number("action_noise", &C::action_noise, 0.1, Range::at_least(0),
           "Std of N(0, noise^2) added once to each demonstrated action, in raw units (m/s for the target "
           "speed, the stored lane-change value), before clipping to the raw action bounds and mapping to "
           "[-1, 1].");
  p.integer("demo_count", &C::demo_count, 0, Range::at_least(0),
            "Use the first N demonstrations of the file (the paper's Table 5: 10/20/40); 0: all.");
  p.choice(
       "encoder_precision", &C::encoder_precision, "fp32", {"fp32", "bf16"},
       "Arithmetic of the image encoder's matmuls in the fit and the queries: fp32, or bf16 operands with "
       "float accumulation and float master weights (opt-in: needs AVX512_BF16; docs/priors.md).")
      .annotate("x-priorlab-keyed-when-set", true);
  p.number("heldout_fraction", &C::heldout_fraction, 0.1, Range::between(0, 0.9),
           "Fraction of the selected demonstrations (whole trajectories, at least one when > 0) held out to "
           "report the held-out NLL; 0 trains on all.");
  switch (rule) {
    case PriorRule::ensemble:
      p.integer("members", &C::members, 5, Range::at_least(1),
                "Ensemble size M (different seeds for init and data order, no bootstrap).");
      p.number("std_offset", &C::std_offset, 0.1, Range::at_least(0),
               "Added to each member's std before the mixture (reference code: 0.1).");
      break;
    case PriorRule::gaussian:
      p.number(
          "std_offset", &C::std_offset, 0.1, Range::at_least(0),
          "Added to the network's std, as the ensemble adds it to each member, so that this prior is the "
          "ensemble's first member alone; 0 gives the bare NLL fit.");
      break;
    case PriorRule::fixed_sigma:
      p.number("sigma", &C::sigma, 0.2, Range::above(0),
               "The constant std in the normalised action space (paper Sec. VI-C: 0.2).");
      break;
  }
  return p;
}

}  // namespace

const Parameters<PriorConfig>& PriorConfig::parameters(PriorRule rule) {
  static const Parameters<PriorConfig> tables[3] = {prior_parameters(PriorRule::gaussian),
                                                    prior_parameters(PriorRule::fixed_sigma),
                                                    prior_parameters(PriorRule::ensemble)};
  return tables[static_cast<int>(rule)];
}

std::string EnsemblePrior::schema(PriorRule rule) {
  json s = PriorConfig::parameters(rule).schema(to_string(rule));
  // `priorlab bench prior` fits with these over the defaults unless told otherwise: two epochs
  // time an epoch as well as a hundred, in a minute rather than an hour.
  s["x-priorlab-bench"] = {{"epochs", 2}};
  return s.dump();
}

PriorConfig PriorConfig::from_json(PriorRule rule, const json& c) {
  PriorConfig p = parameters(rule).bind(c);
  // The rows a rule does not have: no offset for the fixed sigma, one member but the
  // ensemble's, and a sigma only the fixed-sigma rule reads.
  if (rule == PriorRule::fixed_sigma) p.std_offset = 0.0;
  if (rule != PriorRule::fixed_sigma) p.sigma = 1.0;
  if (rule != PriorRule::ensemble) p.members = 1;
  p.bf16 = p.encoder_precision == "bf16";
  return p;
}

std::uint64_t EnsemblePrior::member_seed(std::uint64_t seed, int member) {
  return member_stream(seed, member);
}

struct EnsemblePrior::Networks {
  nn::ObsLayout layout;
  DType obs_dtype = DType::float32;
  int action_dim = 0;
  std::vector<float> low, high;
  std::vector<std::string> action_names;
  std::vector<nn::GaussianPolicy>
      members;  // forward() is not const: query() calls it on copies of the holders
  torch::Device device{torch::kCPU};
  int threads = 1;    // Context::threads: with 2 or more, queries split the members between two threads
  bool bf16 = false;  // PriorConfig::bf16

  void build(int count, std::uint64_t seed, bool seeded) {
    members.clear();
    if (bf16) nn::require_bf16_encoders("prior: encoder_precision", layout.image, device.is_cpu());
    for (int i = 0; i < count; ++i) {
      if (seeded) torch::manual_seed(EnsemblePrior::member_seed(seed, i));
      nn::GaussianPolicy net(layout, action_dim, /*squashed=*/false);
      net->to(device);
      if (bf16) nn::set_encoder_precision(*net, nn::Precision::bf16);
      members.push_back(net);
    }
  }

  // Raw observations (N, *shape) in the file's/environment's dtype, on the CPU -> network input.
  torch::Tensor input(const torch::Tensor& raw) const { return nn::to_network_input(layout, raw).to(device); }

  // (M, N, A) means and stds of the members in [first, last), no grad, eval mode.
  std::pair<torch::Tensor, torch::Tensor> forward(const void* obs, std::int64_t n, int first,
                                                  int last) const {
    torch::NoGradGuard no_grad;
    std::vector<std::int64_t> shape{n};
    shape.insert(shape.end(), layout.shape.begin(), layout.shape.end());
    auto raw = torch::from_blob(const_cast<void*>(obs), shape,
                                torch::TensorOptions().dtype(layout.image ? torch::kUInt8 : torch::kFloat32));
    // Chunk by chunk, every member on the same input tensor: converted once, and the members'
    // encoders share its first-layer patches (on the prior's per-step query of one state, the
    // conversion and im2col were done five times).
    // With two threads or more the members are split between this thread and the helper
    // (run_side_by_side), each pass on one torch thread, as it computes alone.
    std::vector<std::vector<torch::Tensor>> m(static_cast<std::size_t>(last - first)), s(m.size());
    for (std::int64_t b = 0; b < n; b += kQueryChunk) {
      auto x = input(raw.slice(0, b, std::min(n, b + kQueryChunk)));
      auto run = [&](int from, int to) {
        torch::NoGradGuard no_grad_here;  // grad mode is per thread
        nn::SharedFirstLayer shared_first_layer;
        for (int i = from; i < to; ++i) {
          nn::GaussianPolicy net = members[i];
          auto out = net->forward(x);
          m[i - first].push_back(out.mean);
          s[i - first].push_back(out.std);
        }
      };
      const int middle = first + (last - first + 1) / 2;
      if (threads >= 2 && last - first >= 2 && device.is_cpu())
        nn::run_side_by_side([&] { run(first, middle); }, [&] { run(middle, last); });
      else
        run(first, last);
    }
    std::vector<torch::Tensor> means, stds;
    for (std::size_t i = 0; i < m.size(); ++i) {
      means.push_back(torch::cat(m[i], 0));
      stds.push_back(torch::cat(s[i], 0));
    }
    return {torch::stack(means, 0), torch::stack(stds, 0)};
  }
};

EnsemblePrior::EnsemblePrior(PriorRule rule, const json& config, const Context& context)
    : rule_(rule),
      config_json_(config),
      config_(PriorConfig::from_json(rule, config)),
      members_(config_.members),
      seed_(context.seed),
      device_("cpu"),
      threads_(std::max(1, context.threads)),
      log_(context.log),
      env_spec_(context.env_spec) {
  nn::configure_threads(context.threads);
  if (context.device == "cuda") {
    if (torch::cuda::is_available())
      device_ = "cuda";
    else
      context.warn(std::string("prior.") + to_string(rule),
                   "device cuda requested but this LibTorch has no CUDA device: using the CPU");
  } else if (context.device != "cpu" && !context.device.empty()) {
    throw std::invalid_argument(std::string(to_string(rule)) + " prior: unknown device '" + context.device +
                                "' (cpu or cuda)");
  }
}

EnsemblePrior::~EnsemblePrior() = default;

int EnsemblePrior::action_dim() const { return nets_ ? nets_->action_dim : 0; }

void EnsemblePrior::info(const std::string& message) const {
  if (log_) log_->write(LogLevel::info, std::string("prior.") + to_string(rule_), message);
}

void EnsemblePrior::require_networks(const char* what) const {
  if (!nets_ || nets_->members.empty())
    throw std::logic_error(std::string(to_string(rule_)) + " prior: " + what + " before fit() or load()");
}

void EnsemblePrior::check_against_env(const std::string& where, const std::vector<std::int64_t>& shape,
                                      DType dtype, int action_dim, const std::vector<float>& low,
                                      const std::vector<float>& high) const {
  if (!env_spec_) return;
  const EnvSpec& e = *env_spec_;
  auto fail = [&](const std::string& what) {
    throw std::runtime_error(where + ": " + what + " does not match environment '" + e.name + "'");
  };
  if (shape != e.obs_shape)
    fail("observation shape " + shape_text(shape) + " (environment " + shape_text(e.obs_shape) + ")");
  if (dtype != e.obs_dtype) fail(std::string("observation dtype ") + priorlab::to_string(dtype));
  if (action_dim != e.action_dim)
    fail("action dimension " + std::to_string(action_dim) + " (environment " + std::to_string(e.action_dim) +
         ")");
  std::vector<float> elow = e.action_low, ehigh = e.action_high;
  if (elow.empty()) elow.assign(e.action_dim, -1.0f);
  if (ehigh.empty()) ehigh.assign(e.action_dim, 1.0f);
  if (low != elow || high != ehigh) fail("action bounds");
}

namespace {

double mean_nll(nn::GaussianPolicy& net, const torch::Tensor& obs, const torch::Tensor& actions,
                const std::function<torch::Tensor(const torch::Tensor&)>& input, torch::Device device) {
  torch::NoGradGuard no_grad;
  net->eval();
  const std::int64_t n = obs.size(0);
  double sum = 0;
  for (std::int64_t b = 0; b < n; b += kQueryChunk) {
    std::int64_t e = std::min(n, b + kQueryChunk);
    auto out = net->forward(input(obs.slice(0, b, e)));
    sum += nn::gaussian_nll(out.mean, out.std, actions.slice(0, b, e).to(device)).item<double>() *
           static_cast<double>(e - b);
  }
  net->train();
  return sum / static_cast<double>(n);
}

}  // namespace

namespace {

// One member's learning curve: the mean NLL per epoch over its training minibatches, and on the
// held-out frames when there are any.
struct Curve {
  std::vector<double> train, heldout;
};

// What every member is fitted on, and how frames reach a network.
struct FitInputs {
  torch::Tensor train_obs, train_act, held_obs, held_act;
  bool has_heldout = false;
  torch::Device device{torch::kCPU};
  std::function<torch::Tensor(const torch::Tensor&)> batch_input;  // a gathered minibatch
  std::function<torch::Tensor(const torch::Tensor&)> input;        // raw frames (held-out NLL)
};

// One member: `epochs` passes of Adam on the NLL of Eq. (nll) over minibatches in an order of its
// own stream. `progress(epoch, curve)` after each epoch.
Curve fit_member(nn::GaussianPolicy net, const FitInputs& in, const PriorConfig& config,
                 std::uint64_t order_seed, const std::string& name,
                 const std::function<void(int, const Curve&)>& progress) {
  net->train();
  nn::FusedAdam adam(net->parameters(), nn::keras_adam(config.lr, config.adam_beta1), name);
  std::mt19937_64 order_rng(order_seed);
  const std::int64_t n = in.train_obs.size(0);
  std::vector<std::int64_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  Curve curve;
  for (int epoch = 1; epoch <= config.epochs; ++epoch) {
    std::shuffle(order.begin(), order.end(), order_rng);
    double sum = 0;
    for (std::int64_t b = 0; b < n; b += config.batch_size) {
      std::int64_t e = std::min(n, b + config.batch_size);
      auto idx = torch::from_blob(order.data() + b, {e - b}, torch::TensorOptions().dtype(torch::kInt64));
      auto out = net->forward(in.batch_input(in.train_obs.index_select(0, idx)));
      auto loss = nn::gaussian_nll(out.mean, out.std, in.train_act.index_select(0, idx).to(in.device));
      adam.zero_grad();
      loss.backward();
      adam.step();
      sum += loss.item<double>() * static_cast<double>(e - b);
    }
    curve.train.push_back(sum / static_cast<double>(n));  // running mean over the epoch's minibatches
    if (in.has_heldout) curve.heldout.push_back(mean_nll(net, in.held_obs, in.held_act, in.input, in.device));
    progress(epoch, curve);
  }
  net->eval();
  return curve;
}

// f(m) for every member, `workers` at a time, each worker's ops on one thread of its own: members
// share nothing (the oneDNN plans and streams are per thread), so this is the same arithmetic as
// one after the other. On two cores it beats one member at a time with two threads inside each op
// (whose small minibatch ops do not divide well), though by less than two: five members are
// three after two, and two fits share the cache (docs/priors.md). The first error is rethrown.
void for_each_member(int members, int workers, const std::function<void(int)>& f) {
  if (workers <= 1) {
    for (int m = 0; m < members; ++m) f(m);
    return;
  }
  const int outer = at::get_num_threads();
  std::vector<std::exception_ptr> errors(static_cast<std::size_t>(workers));
  std::vector<std::thread> pool;
  for (int w = 0; w < workers; ++w)
    pool.emplace_back([&, w] {
      try {
        at::set_num_threads(1);  // this thread's ops (torch's count is per OpenMP thread)
        for (int m = w; m < members; m += workers) f(m);
      } catch (...) {
        errors[static_cast<std::size_t>(w)] = std::current_exception();
      }
    });
  for (auto& t : pool) t.join();
  at::set_num_threads(outer);
  for (auto& e : errors)
    if (e) std::rethrow_exception(e);
}

// The curves in member order (as one member after the other writes them), after the header.
void write_curves(priorlab::files::OutputFile& file, const std::vector<Curve>& curves, bool has_heldout) {
  std::ostringstream csv;
  csv << "epoch,member,train_nll,heldout_nll\n";
  for (std::size_t m = 0; m < curves.size(); ++m)
    for (std::size_t epoch = 1; epoch <= curves[m].train.size(); ++epoch) {
      csv << epoch << ',' << m << ',' << curves[m].train[epoch - 1] << ',';
      if (has_heldout) csv << curves[m].heldout[epoch - 1];
      csv << '\n';
    }
  file.write(csv.str());
  file.commit();
}

// A member's archive: its file name in a saved prior (and in members/), and its bytes written
// whole, to memory first (torch::save(path) terminates on a full disk).
std::string member_archive_name(int m) { return "member_" + std::to_string(m) + ".pt"; }

void write_member_archive(nn::GaussianPolicy& net, const fs::path& path) {
  std::ostringstream bytes;
  torch::save(net, bytes);
  priorlab::files::write_file(path.string(), bytes.str());
}

// What a fit killed before it finished left half-written (OutputFile's NAME.tmpPID, for the names
// starting with `prefix`): the stage holds its folder alone, so no other live process writes there.
void remove_partial_files(const fs::path& dir, const std::string& prefix) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return;
  std::vector<fs::path> partial;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind(prefix, 0) == 0 && name.find(".tmp", prefix.size()) != std::string::npos)
      partial.push_back(e.path());
  }
  for (const auto& f : partial) fs::remove(f, ec);
}

// The finished members of an interrupted fit, so that a kill or a crash loses at most the member
// being fitted (a roundabout ensemble is five members of about 25 minutes each on one core). Each
// member, once fitted, goes to WORK/members/: its archive, then a JSON with its learning curve and
// what its fit read, renamed into place last, so that a member counts only when both are whole. A
// fit in the same folder loads those members instead of fitting them again. A member's fit reads
// only its own two seeds, the demonstrations, the config and the kernels (for_each_member: the
// members share nothing), so a member loaded is bit for bit the one a fit from scratch makes; the
// JSON's `inputs` must equal this fit's, else the member is fitted again. The folder goes once the
// fit is complete: the prior itself is what save() writes.
class FinishedMembers {
 public:
  FinishedMembers(const fs::path& work_dir, json inputs)
      : dir_(work_dir / "members"), inputs_(std::move(inputs)) {
    remove_partial_files(dir_, "member_");
  }

  // The member's curve, its weights loaded into `net`; nothing (and `why` set when there was a
  // record) when it has to be fitted.
  std::optional<Curve> load(int m, nn::GaussianPolicy& net, std::string* why) const {
    const fs::path record = record_file(m), archive = archive_file(m);
    std::error_code ec;
    if (!fs::exists(record, ec)) return std::nullopt;
    try {
      std::ifstream in(record);
      const json r = json::parse(in);
      if (r.at("inputs") != member_inputs(m)) {
        *why = record.string() + " was fitted from other inputs (config, seeds, demonstrations or kernels)";
        return std::nullopt;
      }
      torch::load(net, archive.string(), torch::Device(torch::kCPU));
      Curve curve;
      curve.train = r.at("train").get<std::vector<double>>();
      curve.heldout = r.at("heldout").get<std::vector<double>>();
      return curve;
    } catch (const std::exception& e) {
      *why = record.string() + " or its archive is unreadable (" + std::string(e.what()).substr(0, 200) + ")";
      return std::nullopt;
    }
  }

  void save(int m, nn::GaussianPolicy& net, const Curve& curve) const {
    fs::create_directories(dir_);
    write_member_archive(net, archive_file(m));
    const json r = {{"inputs", member_inputs(m)}, {"train", curve.train}, {"heldout", curve.heldout}};
    priorlab::files::write_file(record_file(m).string(), r.dump() + "\n");
  }

  void remove() const {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }

 private:
  fs::path archive_file(int m) const { return dir_ / member_archive_name(m); }
  fs::path record_file(int m) const { return dir_ / ("member_" + std::to_string(m) + ".json"); }
  json member_inputs(int m) const {
    json in = inputs_;
    in["member"] = m;
    return in;
  }

  fs::path dir_;
  json inputs_;
};

// What every member's fit reads besides its own seeds: the kernels enter as the settings that
// choose them (docs/portability.md) and the CPU features that native kernels follow.
json fit_inputs_record(const json& config, std::uint64_t seed, const std::string& demonstrations,
                       const DemoData& data) {
  json kernels = json::object();
  for (const char* name : {"DNNL_MAX_CPU_ISA", "ATEN_CPU_CAPABILITY", "OPENBLAS_CORETYPE",
                           "PRIORLAB_BYTE_PATCHES", "PRIORLAB_ENCODER_BACKEND"}) {
    const char* v = std::getenv(name);
    kernels[name] = v ? v : "";
  }
  const json cpu = {{"avx2", __builtin_cpu_supports("avx2") != 0},
                    {"avx512f", __builtin_cpu_supports("avx512f") != 0},
                    {"avx512vbmi", __builtin_cpu_supports("avx512vbmi") != 0},
                    {"avx512bf16", __builtin_cpu_supports("avx512bf16") != 0}};
  std::error_code ec;
  return {{"format", 1},
          {"config", config},
          {"seed", seed},
          {"demonstrations_bytes", fs::file_size(demonstrations, ec)},
          {"train_demos", data.train.demos},
          {"heldout_demos", data.heldout.demos},
          {"train_frames", data.train.samples},
          {"heldout_frames", data.heldout.samples},
          {"kernels", kernels},
          {"cpu", cpu}};
}

// The demonstrations' frames and actions as tensors over their buffers (no copy), and how a
// minibatch or a raw frame reaches the networks.
FitInputs fit_inputs(DemoData& data, bool image, torch::Device device,
                     std::function<torch::Tensor(const torch::Tensor&)> input) {
  const DemoFileInfo& fi = data.info;
  auto to_tensors = [&](DemoSplit& split) {
    std::vector<std::int64_t> shape{split.samples};
    shape.insert(shape.end(), fi.obs_shape.begin(), fi.obs_shape.end());
    auto obs = torch::from_blob(split.obs.data(), shape,
                                torch::TensorOptions().dtype(image ? torch::kUInt8 : torch::kFloat32));
    auto act =
        torch::from_blob(split.actions.data(), {split.samples, static_cast<std::int64_t>(fi.action_dim())},
                         torch::TensorOptions().dtype(torch::kFloat32));
    return std::make_pair(obs, act);
  };
  FitInputs in;
  std::tie(in.train_obs, in.train_act) = to_tensors(data.train);
  std::tie(in.held_obs, in.held_act) = to_tensors(data.heldout);
  in.has_heldout = data.heldout.samples > 0;
  in.device = device;
  in.input = input;
  // Image minibatches are gathered from the file's HWC bytes and handed to the networks as they
  // are (channels-last): the gather is the one copy.
  in.batch_input = [image, device, input](const torch::Tensor& gathered) {
    return image ? gathered.permute({0, 3, 1, 2}).to(device) : input(gathered);
  };
  return in;
}

// The fit's figures (PriorFitReport::final), with the prior as it is queried (offset, mixture or
// fixed sigma) on the held-out frames.
PriorFitReport fit_report(const Prior& prior, const DemoData& data, const FitInputs& in,
                          const std::string& csv_name, int epochs, double final_train, double final_heldout,
                          double seconds) {
  PriorFitReport report;
  report.metrics_csv = csv_name;
  report.final["train_nll"] = final_train;  // mean over members, last epoch
  report.final["train_frames"] = static_cast<double>(data.train.samples);
  report.final["train_demos"] = static_cast<double>(data.train.demos.size());
  report.final["heldout_demos"] = static_cast<double>(data.heldout.demos.size());
  report.final["heldout_frames"] = static_cast<double>(data.heldout.samples);
  report.final["fit_seconds"] = seconds;
  report.final["seconds_per_epoch"] = seconds / epochs;  // all members together
  if (in.has_heldout) {
    report.final["heldout_nll"] = final_heldout;
    std::vector<float> mean(in.held_act.numel()), std(in.held_act.numel());
    prior.query(data.heldout.obs.data(), static_cast<int>(data.heldout.samples), mean.data(), std.data());
    auto m = torch::from_blob(mean.data(), in.held_act.sizes(), torch::kFloat32);
    auto s = torch::from_blob(std.data(), in.held_act.sizes(), torch::kFloat32);
    report.final["heldout_nll_prior"] = nn::gaussian_nll(m, s, in.held_act).item<double>();
  }
  return report;
}

}  // namespace

std::unique_ptr<EnsemblePrior::Networks> EnsemblePrior::networks_for(const std::string& demonstrations,
                                                                     const DemoFileInfo& fi) const {
  auto nets = std::make_unique<Networks>();
  nets->layout.shape = fi.obs_shape;
  nets->layout.image = fi.obs_dtype == DType::uint8 && fi.obs_shape.size() == 3;
  if (!nets->layout.image && fi.obs_dtype != DType::float32)
    throw std::runtime_error(demonstrations + ": uint8 observations must be HWC image stacks, got shape " +
                             shape_text(fi.obs_shape));
  nets->obs_dtype = fi.obs_dtype;
  nets->action_dim = fi.action_dim();
  nets->low = fi.action_low;
  nets->high = fi.action_high;
  nets->action_names = fi.action_names;
  nets->device = torch::Device(device_ == "cuda" ? torch::kCUDA : torch::kCPU);
  nets->threads = threads_;
  nets->bf16 = config_.bf16;
  return nets;
}

PriorFitReport EnsemblePrior::fit(const std::string& demonstrations, const std::string& work_dir) {
  const auto started = std::chrono::steady_clock::now();
  DemoDataOptions options;
  options.demo_count = config_.demo_count;
  options.heldout_fraction = config_.heldout_fraction;
  options.action_noise = config_.action_noise;
  options.seed = seed_;
  DemoData data = load_demo_data(demonstrations, options);
  const DemoFileInfo& fi = data.info;
  check_against_env(demonstrations, fi.obs_shape, fi.obs_dtype, fi.action_dim(), fi.action_low,
                    fi.action_high);
  std::unique_ptr<Networks> nets = networks_for(demonstrations, fi);

  const Networks& n_ref = *nets;
  FitInputs in = fit_inputs(data, nets->layout.image, nets->device,
                            [&n_ref](const torch::Tensor& raw) { return n_ref.input(raw); });

  fs::create_directories(work_dir);
  const std::string csv_name = "prior_metrics.csv";
  const fs::path csv_file = fs::path(work_dir) / csv_name;
  remove_partial_files(work_dir, csv_name);
  priorlab::files::OutputFile csv(
      csv_file.string());  // opened first: an unwritable folder fails before the fit
  const int workers = nets->device.is_cpu() ? std::min(threads_, members_) : 1;
  info("fitting " + std::to_string(members_) + " member(s) on " + std::to_string(data.train.demos.size()) +
       " demonstrations (" + std::to_string(data.train.samples) + " frames), " +
       std::to_string(data.heldout.demos.size()) + " held out (" + std::to_string(data.heldout.samples) +
       " frames), device " + device_ +
       (workers > 1 ? ", " + std::to_string(workers) + " members at a time" : ""));

  nets->build(members_, seed_, /*seeded=*/true);
  std::vector<Curve> curves(static_cast<std::size_t>(members_));
  std::mutex log_mutex;
  const FinishedMembers finished(work_dir, fit_inputs_record(config_json_, seed_, demonstrations, data));
  for_each_member(members_, workers, [&](int m) {
    std::string why;
    if (auto kept = finished.load(m, nets->members[m], &why)) {
      nets->members[m]->to(nets->device);
      nets->members[m]->eval();
      curves[static_cast<std::size_t>(m)] = *kept;
      std::lock_guard<std::mutex> lock(log_mutex);
      info("member " + std::to_string(m + 1) + "/" + std::to_string(members_) +
           ": fitted before this fit was interrupted, loaded from members/" + member_archive_name(m));
      return;
    }
    if (!why.empty()) {
      std::lock_guard<std::mutex> lock(log_mutex);
      info("member " + std::to_string(m + 1) + "/" + std::to_string(members_) + ": fitted again: " + why);
    }
    auto progress = [&](int epoch, const Curve& curve) {
      if (epoch % 10 != 0 && epoch != config_.epochs) return;
      std::ostringstream line;
      line << "member " << m + 1 << "/" << members_ << " epoch " << epoch << "/" << config_.epochs
           << " train_nll " << curve.train.back();
      if (in.has_heldout) line << " heldout_nll " << curve.heldout.back();
      std::lock_guard<std::mutex> lock(log_mutex);
      info(line.str());
    };
    curves[static_cast<std::size_t>(m)] =
        fit_member(nets->members[m], in, config_, data_order_stream(seed_, m),
                   "ensemble member " + std::to_string(m), progress);
    finished.save(m, nets->members[m], curves[static_cast<std::size_t>(m)]);
  });
  write_curves(csv, curves, in.has_heldout);
  finished.remove();
  double final_train = 0, final_heldout = 0;
  for (const Curve& curve : curves) {
    final_train += curve.train.back() / members_;
    if (in.has_heldout) final_heldout += curve.heldout.back() / members_;
  }
  nets_ = std::move(nets);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();

  PriorFitReport report =
      fit_report(*this, data, in, csv_name, config_.epochs, final_train, final_heldout, seconds);
  fit_summary_ = {{"demonstrations", demonstrations},
                  {"train_demos", data.train.demos},
                  {"heldout_demos", data.heldout.demos},
                  {"final", report.final}};
  // The fit's units of work, so that a reader of the report (bench prior, the results site's
  // speed) can put its time per member and epoch without knowing this prior's keys. Not in the
  // sidecar's summary above: the ledger hashes the saved prior, and priors fitted before this
  // figure existed must hash as they did.
  report.final["member_epochs"] = static_cast<double>(config_.epochs) * members_;
  return report;
}

void EnsemblePrior::query(const void* obs, int n, float* mean, float* std) const {
  require_networks("query()");
  if (n <= 0) return;
  const int count = rule_ == PriorRule::ensemble ? members_ : 1;
  auto [means, stds] = nets_->forward(obs, n, 0, count);
  torch::Tensor m, s;
  if (rule_ == PriorRule::ensemble) {
    auto mix = mixture_moments(means, stds, config_.std_offset);
    m = mix.mean;
    s = mix.std;
  } else if (rule_ == PriorRule::gaussian) {
    m = means[0];
    s = stds[0] + config_.std_offset;
  } else {
    m = means[0];
    s = torch::full_like(m, config_.sigma);
  }
  m = m.to(torch::kCPU, torch::kFloat32).contiguous();
  s = s.to(torch::kCPU, torch::kFloat32).contiguous();
  std::memcpy(mean, m.data_ptr<float>(), sizeof(float) * m.numel());
  std::memcpy(std, s.data_ptr<float>(), sizeof(float) * s.numel());
}

void EnsemblePrior::query_member(int member, const void* obs, int n, float* mean, float* std) const {
  require_networks("query_member()");
  if (member < 0 || member >= static_cast<int>(nets_->members.size()))
    throw std::out_of_range(std::string(to_string(rule_)) + " prior: no member " + std::to_string(member));
  auto [means, stds] = nets_->forward(obs, n, member, member + 1);
  auto m = means[0].to(torch::kCPU).contiguous();
  auto s = (stds[0] + config_.std_offset).to(torch::kCPU).contiguous();
  std::memcpy(mean, m.data_ptr<float>(), sizeof(float) * m.numel());
  std::memcpy(std, s.data_ptr<float>(), sizeof(float) * s.numel());
}

void EnsemblePrior::save(const std::string& dir) const {
  require_networks("save()");
  fs::create_directories(dir);
  json files = json::array();
  for (int i = 0; i < members_; ++i) {
    const std::string name = member_archive_name(i);
    write_member_archive(nets_->members[i], fs::path(dir) / name);
    files.push_back(name);
  }
  std::vector<std::uint64_t> seeds;
  for (int i = 0; i < members_; ++i) seeds.push_back(member_seed(seed_, i));
  json sidecar = {{"format", kFormat},
                  {"format_version", kFormatVersion},
                  {"component", to_string(rule_)},
                  {"config", config_json_},
                  {"seed", seed_},
                  {"obs",
                   {{"shape", nets_->layout.shape},
                    {"dtype", priorlab::to_string(nets_->obs_dtype)},
                    {"image", nets_->layout.image}}},
                  {"action_dim", nets_->action_dim},
                  {"action_low", nets_->low},
                  {"action_high", nets_->high},
                  {"action_names", nets_->action_names},
                  {"members", members_},
                  {"member_files", files},
                  {"member_seeds", seeds},
                  {"network", "torch_common GaussianPolicy (plain, softplus std)"},
                  {"fit", fit_summary_}};
  priorlab::files::write_file((fs::path(dir) / kSidecar).string(), sidecar.dump(2) + "\n");
}

void EnsemblePrior::load(const std::string& dir) {
  const fs::path path = fs::path(dir) / kSidecar;
  const std::string where = path.string();
  std::ifstream in(path);
  if (!in) throw std::runtime_error(where + ": no such file: " + dir + " is not a saved prior");
  json s;
  try {
    s = json::parse(in);
  } catch (const json::exception& e) {
    throw std::runtime_error(where + ": not valid JSON: " + e.what());
  }
  auto fail = [&](const std::string& what) { throw std::runtime_error(where + ": " + what); };
  try {
    if (s.value("format", std::string()) != kFormat)
      fail("not a priorlab prior sidecar (format '" + s.value("format", std::string()) + "')");
    if (s.value("format_version", 0) != kFormatVersion)
      fail("format_version " + std::to_string(s.value("format_version", 0)) + ", this plugin reads " +
           std::to_string(kFormatVersion));
    const std::string component = s.at("component").get<std::string>();
    if (component != to_string(rule_))
      fail("holds a '" + component + "' prior, but this component is '" + to_string(rule_) + "'");
    const int members = s.at("members").get<int>();
    if (members != members_)
      fail("holds " + std::to_string(members) + " member(s), the config asks for " +
           std::to_string(members_));
    auto nets = std::make_unique<Networks>();
    nets->layout.shape = s.at("obs").at("shape").get<std::vector<std::int64_t>>();
    nets->layout.image = s.at("obs").at("image").get<bool>();
    nets->obs_dtype = s.at("obs").at("dtype").get<std::string>() == "uint8" ? DType::uint8 : DType::float32;
    nets->action_dim = s.at("action_dim").get<int>();
    nets->low = s.at("action_low").get<std::vector<float>>();
    nets->high = s.at("action_high").get<std::vector<float>>();
    nets->action_names = s.value("action_names", std::vector<std::string>{});
    nets->device = torch::Device(device_ == "cuda" ? torch::kCUDA : torch::kCPU);
    nets->threads = threads_;
    nets->bf16 = config_.bf16;
    check_against_env(where, nets->layout.shape, nets->obs_dtype, nets->action_dim, nets->low, nets->high);
    const auto files = s.at("member_files").get<std::vector<std::string>>();
    if (static_cast<int>(files.size()) != members)
      fail("member_files lists " + std::to_string(files.size()) + " files for " + std::to_string(members) +
           " members");
    nets->build(members, 0, /*seeded=*/false);
    for (int i = 0; i < members; ++i) {
      fs::path file = fs::path(dir) / files[i];
      if (!fs::exists(file)) fail("member archive " + file.string() + " is missing");
      try {
        torch::load(nets->members[i], file.string(), torch::Device(torch::kCPU));
      } catch (const c10::Error& e) {
        fail("member archive " + file.string() +
             " does not fit the network of the sidecar: " + e.what_without_backtrace());
      }
      nets->members[i]->to(nets->device);
      nets->members[i]->eval();
    }
    seed_ = s.value("seed", seed_);
    fit_summary_ = s.value("fit", json::object());
    nets_ = std::move(nets);
  } catch (const json::exception& e) {
    fail(std::string("malformed sidecar: ") + e.what());
  }
}

}  // namespace priorlab::priors
