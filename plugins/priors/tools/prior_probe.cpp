// prior_probe: what a fitted ensemble's three priors say about states (docs/priors.md). The
// ensemble prior's member 0 is exactly the gaussian and fixed_sigma priors' network for the same
// seed (ensemble_prior.h), so one fit answers for all three rules:
//   ensemble     the moment-matched mixture of the members ("policy + model uncertainty");
//   gaussian     member 0 with its std + std_offset ("policy uncertainty");
//   fixed_sigma  member 0's mean with the constant sigma ("fixed uncertainty").
// For each rule it reports the std on the states of the demonstrations the prior was fitted on,
// on other states (a file of episodes the demonstrator drove on the test flows), step by step
// along those episodes, and, for a prior fitted with demonstrations held out, its NLL on the
// held-out demonstrations' recorded actions (the fit's own NLL, without the fit's action noise);
// with --heldout-curves (that fit's prior_metrics.csv), its members' train and held-out NLL by
// epoch as the fit logged them (the networks' own std, without std_offset), and each member's
// epoch of lowest held-out NLL: whether the fit's epochs overfit demonstrations it did not see.
// --frames-csv FILE writes every state's answers, one row per frame of every --states set (set,
// episode, frame; the driver's recorded target speed; each rule's target speed and std; each
// policy's target speed and KL), to join with the set's `demos collect --scene-trace` rows
// (its step = frame + 1): what the prior and a policy say where the scene says something.
// With --policy, it also says how far a trained policy is from the ensemble prior on each state
// set: KL(pi || pi_E) per state, the quantity the value penalty charges and the policy constraint
// bounds by its batch average (issue 30: where a constrained policy drives away from the prior),
// over all the set's states and split by what the set's driver did there: commanded a stop
// (target speed below --stop-below m/s, the waiting at the line) or went on.
//
//   prior_probe --prior DIR --demos FILE --states NAME=FILE [--states ...] [--heldout-prior DIR
//               [--heldout-curves CSV]] [--frames-csv FILE] [--sigma 0.2] [--policy NAME=RUN [--policy ...]]
//               [--stop-below 0.1]
//               [--epsilon 0.8]
//
// RUN is a run folder of an actor-critic with a KL regulariser (value_penalty or
// policy_constraint: their policy is the plain Gaussian the KL is taken of), or its ledger record
// made with --with-policy; its best policy (best/agent/policy.pt, a record's policy/policy.pt) is
// probed, and its config.json names the regulariser and its epsilon, and the prior it was trained
// against (/prior/name and sigma), which the --prior ensemble answers for: the KL and the prior's
// target speed are that rule's.
// share_kl_above_epsilon counts the states whose KL exceeds --epsilon (the paper's 0.8 nats).
//
// Each --states file is a demonstration file of whole episodes (`priorlab demos collect
// --keep-all --split test`): the task's own demonstrator on the test flows (new traffic, the
// same driving), another driver (the other style's demonstrator, or the same one without a
// manoeuvre) for states off the demonstrations.
// DIR is a saved ensemble prior (prior.json and member_<i>.pt: a prior stage's prior/ folder or
// the ledger's carried copy). The JSON goes to stdout; docs/priors.md shows how the results page
// draws it.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "ensemble_prior.h"
#include "priorlab/demo_file.h"
#include "priorlab/schema_defaults.h"
#include "priorlab/torch/demo_dataset.h"
#include "priorlab/torch/gaussian.h"
#include "priorlab/torch/networks.h"
#include "priorlab/torch/observations.h"
#include "trained_policy.h"

using nlohmann::json;
using namespace priorlab;
using namespace priorlab::priors;
namespace fs = std::filesystem;

namespace {

const PriorRule kRules[] = {PriorRule::ensemble, PriorRule::gaussian, PriorRule::fixed_sigma};

struct Loaded {
  std::unique_ptr<EnsemblePrior> prior;
  json sidecar;
};

// The saved ensemble with the config block it was fitted with (the schema completes it).
Loaded load_ensemble(const std::string& dir) {
  const fs::path sidecar_path = fs::path(dir) / "prior.json";
  std::ifstream in(sidecar_path);
  if (!in) throw std::runtime_error(sidecar_path.string() + ": no such file (not a saved prior)");
  Loaded l;
  l.sidecar = json::parse(in);
  if (l.sidecar.value("component", std::string()) != "ensemble")
    throw std::runtime_error(
        sidecar_path.string() + ": holds a '" + l.sidecar.value("component", std::string()) +
        "' prior; the probe needs an ensemble (its member 0 is the other two rules' network)");
  json config = with_schema_defaults(EnsemblePrior::schema(PriorRule::ensemble),
                                     l.sidecar.value("config", json::object()));
  Context context;
  context.seed = l.sidecar.value("seed", std::uint64_t{0});
  context.threads = 1;
  l.prior = std::make_unique<EnsemblePrior>(PriorRule::ensemble, config, context);
  l.prior->load(dir);
  return l;
}

// One rule's (mean, std) of n frames, in chunks (an image batch of thousands of frames is GBs).
void ask(const EnsemblePrior& prior, PriorRule rule, double sigma, const unsigned char* obs,
         std::size_t obs_bytes, long n, int dim, std::vector<float>& mean, std::vector<float>& std) {
  mean.assign(static_cast<std::size_t>(n) * dim, 0.0f);
  std.assign(static_cast<std::size_t>(n) * dim, 0.0f);
  const long chunk = 256;
  for (long at = 0; at < n; at += chunk) {
    const int k = static_cast<int>(std::min(chunk, n - at));
    const unsigned char* o = obs + static_cast<std::size_t>(at) * obs_bytes;
    float* m = mean.data() + static_cast<std::size_t>(at) * dim;
    float* s = std.data() + static_cast<std::size_t>(at) * dim;
    if (rule == PriorRule::ensemble) {
      prior.query(o, k, m, s);
    } else {
      prior.query_member(0, o, k, m, s);
      if (rule == PriorRule::fixed_sigma)
        std::fill(s, s + static_cast<std::size_t>(k) * dim, static_cast<float>(sigma));
    }
  }
}

double quantile_of(std::vector<double> v, double q) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(std::lround(q * static_cast<double>(v.size() - 1)))];
}

// Per action dimension: the mean std and its 10th, 50th and 90th percentiles over the frames.
json std_summary(const std::vector<float>& std, long frames, int dim, const std::vector<std::string>& names) {
  json out = {{"frames", frames}, {"dims", json::array()}};
  for (int d = 0; d < dim; ++d) {
    std::vector<double> v;
    v.reserve(static_cast<std::size_t>(frames));
    for (long i = 0; i < frames; ++i) v.push_back(std[static_cast<std::size_t>(i) * dim + d]);
    double sum = 0;
    for (double x : v) sum += x;
    out["dims"].push_back({{"action", d < static_cast<int>(names.size()) ? names[d] : std::to_string(d)},
                           {"std_mean", frames ? sum / static_cast<double>(frames) : std::nan("")},
                           {"std_p10", quantile_of(v, 0.1)},
                           {"std_p50", quantile_of(v, 0.5)},
                           {"std_p90", quantile_of(v, 0.9)}});
  }
  return out;
}

struct Frames {
  std::vector<unsigned char> obs;
  std::vector<float> actions;      // normalised to [-1, 1]
  std::vector<float> raw_actions;  // as recorded
  std::vector<long> lengths;
  json episodes = json::array();
};

// The frames of the episodes `take` picks (every one when it is empty), their actions as the fit
// takes them (clamped to the action space, normalised; without its noise).
Frames read_frames(const DemoReader& reader, const std::set<int>& take) {
  Frames f;
  const DemoFileInfo& info = reader.info();
  const int dim = info.action_dim();
  for (int i = 0; i < info.episodes; ++i) {
    if (!take.empty() && !take.count(i)) continue;
    DemoEpisode e = reader.episode(i);
    f.obs.insert(f.obs.end(), e.obs.begin(), e.obs.end());
    f.raw_actions.insert(f.raw_actions.end(), e.actions.begin(), e.actions.end());
    for (long t = 0; t < e.length; ++t)
      for (int d = 0; d < dim; ++d)
        f.actions.push_back(prepare_action(e.actions[static_cast<std::size_t>(t) * dim + d], 0.0f,
                                           info.action_low[d], info.action_high[d]));
    f.lengths.push_back(e.length);
    f.episodes.push_back({{"index", i}, {"flow", e.flow}, {"length", e.length}, {"success", e.success}});
  }
  return f;
}

// The fit's NLL (ensemble_prior.h): 0.5 mean(log(s^2 + 1e-6) + (y - m)^2 / (s^2 + 1e-6)).
double gaussian_nll(const std::vector<float>& mean, const std::vector<float>& std,
                    const std::vector<float>& y) {
  double sum = 0;
  for (std::size_t i = 0; i < y.size(); ++i) {
    const double v = static_cast<double>(std[i]) * std[i] + 1e-6, r = y[i] - mean[i];
    sum += std::log(v) + r * r / v;
  }
  return y.empty() ? std::nan("") : 0.5 * sum / static_cast<double>(y.size());
}

std::set<int> indices(const json& list) {
  std::set<int> out;
  for (const auto& x : list) out.insert(x.get<int>());
  return out;
}

// A trained policy to probe: its best policy network and the regulariser its run trained it with.
struct Policy {
  std::string name, run, regulariser;
  double epsilon = std::nan("");  // the policy constraint's tolerance (nats); none for the penalty
  // The prior it was trained against, as one of the --prior ensemble's rules (its member 0 is
  // the gaussian and fixed_sigma priors' network for the same seed): the run's /prior block.
  PriorRule rule = PriorRule::ensemble;
  double sigma = 0.2;
  nn::GaussianPolicy net{nullptr};
  nn::ObsLayout layout;
};

Policy load_policy(const std::string& name, const std::string& run, const DemoFileInfo& info) {
  const agents::RunSettings settings = agents::read_run_settings(run);
  Policy p;
  p.name = name;
  p.run = run;
  p.regulariser = settings.regulariser.value("name", std::string());
  if (settings.agent != "actor_critic" ||
      (p.regulariser != "value_penalty" && p.regulariser != "policy_constraint"))
    throw std::runtime_error(settings.config_path + ": /train/agent is '" + settings.agent +
                             "' with regulariser '" + p.regulariser +
                             "'; the probe needs actor_critic with value_penalty or policy_constraint (the "
                             "plain Gaussian policy that the KL is taken of)");
  if (p.regulariser == "policy_constraint") p.epsilon = settings.regulariser.value("epsilon", 0.8);
  const json prior = settings.config.value("prior", json::object());
  const std::string rule = prior.value("name", std::string("ensemble"));
  bool known = false;
  for (PriorRule r : kRules)
    if (rule == to_string(r)) p.rule = r, known = true;
  if (!known)
    throw std::runtime_error(settings.config_path + ": /prior/name is '" + rule +
                             "'; the probe answers for ensemble, gaussian and fixed_sigma");
  p.sigma = prior.value("sigma", 0.2);
  p.layout.shape = info.obs_shape;
  p.layout.image = info.obs_dtype == DType::uint8 && info.obs_shape.size() == 3;
  p.net = agents::load_best_policy(run, p.layout, info.action_dim(), /*squashed=*/false);
  return p;
}

// The policy's (mean, std) of n frames, in chunks as ask() does.
void ask_policy(Policy& policy, const unsigned char* obs, std::size_t obs_bytes, long n, int dim,
                std::vector<float>& mean, std::vector<float>& std) {
  torch::NoGradGuard no_grad;
  mean.assign(static_cast<std::size_t>(n) * dim, 0.0f);
  std.assign(static_cast<std::size_t>(n) * dim, 0.0f);
  const long chunk = 256;
  for (long at = 0; at < n; at += chunk) {
    const long k = std::min(chunk, n - at);
    auto out = policy.net->forward(
        nn::observations_to_tensor(policy.layout, obs + static_cast<std::size_t>(at) * obs_bytes, k));
    auto m = out.mean.contiguous(), s = out.std.contiguous();
    std::copy(m.data_ptr<float>(), m.data_ptr<float>() + k * dim,
              mean.data() + static_cast<std::size_t>(at) * dim);
    std::copy(s.data_ptr<float>(), s.data_ptr<float>() + k * dim,
              std.data() + static_cast<std::size_t>(at) * dim);
  }
}

// KL(pi || pi_E) of each frame, summed over the action dimensions: the regularisers' own
// nn::gaussian_kl (priorlab/torch/gaussian.h), so the probe measures what training measured.
std::vector<double> frame_kl(const std::vector<float>& m1, const std::vector<float>& s1,
                             const std::vector<float>& m2, const std::vector<float>& s2, long n, int dim) {
  auto t = [&](const std::vector<float>& v) {
    return torch::from_blob(const_cast<float*>(v.data()), {n, dim}, torch::kFloat32);
  };
  auto kl = nn::gaussian_kl(t(m1), t(s1), t(m2), t(s2)).to(torch::kFloat64).contiguous();
  return std::vector<double>(kl.data_ptr<double>(), kl.data_ptr<double>() + n);
}

// Action 0 of a normalised answer as a target speed: clipped to the action box, in m/s.
double target_speed_mps(float normalised, const DemoFileInfo& info) {
  return static_cast<double>(
      raw_action(std::clamp(normalised, -1.0f, 1.0f), info.action_low[0], info.action_high[0]));
}

// One group of frames: how far the policy is from the prior there, and the target speed (action
// 0, in m/s as the environment applies it: clipped to the action box) the policy's mean, the
// prior's mean and the set's driver command.
json policy_group(const std::vector<long>& frames, const std::vector<double>& kl, double epsilon,
                  const std::vector<float>& policy_mean, const std::vector<float>& prior_mean,
                  const Frames& set, const DemoFileInfo& info) {
  const int dim = info.action_dim();
  std::vector<double> v;
  double sum = 0, above = 0, pol = 0, pri = 0, drv = 0;
  auto speed = [&](float normalised) { return target_speed_mps(normalised, info); };
  for (long i : frames) {
    const std::size_t at = static_cast<std::size_t>(i) * dim;
    v.push_back(kl[static_cast<std::size_t>(i)]);
    sum += kl[static_cast<std::size_t>(i)];
    if (kl[static_cast<std::size_t>(i)] > epsilon) above += 1;
    pol += speed(policy_mean[at]);
    pri += speed(prior_mean[at]);
    drv += set.raw_actions[at];
  }
  const double n = static_cast<double>(frames.size());
  const double none = std::nan("");
  return {{"frames", frames.size()},
          {"kl_mean", n ? sum / n : none},
          {"kl_p50", quantile_of(v, 0.5)},
          {"kl_p90", quantile_of(v, 0.9)},
          {"share_kl_above_epsilon", n ? above / n : none},
          {"target_speed_policy", n ? pol / n : none},
          {"target_speed_prior", n ? pri / n : none},
          {"target_speed_driver", n ? drv / n : none}};
}

// A fit's prior_metrics.csv (epoch,member,train_nll,heldout_nll, one row per epoch and member)
// as per-member curves, each with its epoch of lowest held-out NLL (the first, on ties).
json fit_curves(const std::string& file) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error(file + ": cannot be read");
  std::string line;
  if (!std::getline(in, line) || line != "epoch,member,train_nll,heldout_nll")
    throw std::runtime_error(file + ": line 1: expected the header epoch,member,train_nll,heldout_nll");
  std::map<int, std::pair<std::vector<double>, std::vector<double>>> members;
  for (int row = 2; std::getline(in, line); ++row) {
    int epoch = 0, member = 0;
    double train = 0, held = 0;
    char tail = 0;
    if (std::sscanf(line.c_str(), "%d,%d,%lf,%lf%c", &epoch, &member, &train, &held, &tail) != 4)
      throw std::runtime_error(
          file + ": line " + std::to_string(row) +
          ": expected epoch,member,train_nll,heldout_nll (a fit with demonstrations held out)");
    auto& [t, h] = members[member];
    if (epoch != static_cast<int>(t.size()) + 1)
      throw std::runtime_error(file + ": line " + std::to_string(row) + ": member " + std::to_string(member) +
                               " epoch " + std::to_string(epoch) + " out of order");
    t.push_back(train);
    h.push_back(held);
  }
  if (members.empty()) throw std::runtime_error(file + ": no epochs");
  json out = {{"file", file}, {"members", json::array()}};
  for (const auto& [m, curve] : members) {
    const auto& held = curve.second;
    const auto best = std::min_element(held.begin(), held.end()) - held.begin();
    out["members"].push_back({{"member", m},
                              {"train_nll", curve.first},
                              {"heldout_nll", held},
                              {"best_epoch", best + 1},
                              {"best_heldout_nll", held[static_cast<std::size_t>(best)]}});
  }
  return out;
}

int usage(const char* why) {
  std::cerr << "prior_probe: " << why
            << "\nusage: prior_probe --prior DIR --demos FILE --states NAME=FILE [--states ...] "
               "[--heldout-prior DIR [--heldout-curves CSV]] [--frames-csv FILE] "
               "[--sigma 0.2] [--policy NAME=RUN ...] [--stop-below 0.1] [--epsilon 0.8]\n";
  return 2;
}

}  // namespace

// A tool for people: argument parsing, then the probes in the order the output lists them; kept
// in one piece so that it reads top to bottom.
int main(int argc, char** argv) {
  std::string prior_dir, demos_file, heldout_dir, heldout_curves, frames_csv;
  std::vector<std::pair<std::string, std::string>> state_files;  // name, file
  std::vector<std::pair<std::string, std::string>> policy_runs;  // name, run folder
  double sigma = 0.2;                                            // fixed_sigma's schema default, the paper's
  double stop_below = 0.1;  // m/s: time_split's standing threshold, here on the driver's command
  double epsilon = 0.8;     // the KL a state counts as far from the prior above: the paper's eps
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) throw std::runtime_error(a + " needs a value");
      return argv[++i];
    };
    try {
      if (a == "--prior")
        prior_dir = next();
      else if (a == "--demos")
        demos_file = next();
      else if (a == "--states") {
        const std::string v = next();
        const auto eq = v.find('=');
        if (eq == std::string::npos || eq == 0)
          return usage(("--states " + v + ": expected NAME=FILE").c_str());
        state_files.emplace_back(v.substr(0, eq), v.substr(eq + 1));
      } else if (a == "--policy") {
        const std::string v = next();
        const auto eq = v.find('=');
        if (eq == std::string::npos || eq == 0)
          return usage(("--policy " + v + ": expected NAME=RUN").c_str());
        policy_runs.emplace_back(v.substr(0, eq), v.substr(eq + 1));
      } else if (a == "--stop-below")
        stop_below = std::stod(next());
      else if (a == "--epsilon")
        epsilon = std::stod(next());
      else if (a == "--heldout-prior")
        heldout_dir = next();
      else if (a == "--heldout-curves")
        heldout_curves = next();
      else if (a == "--frames-csv")
        frames_csv = next();
      else if (a == "--sigma")
        sigma = std::stod(next());
      else
        return usage(("unknown argument " + a).c_str());
    } catch (const std::exception& e) {
      return usage(e.what());
    }
  }
  if (prior_dir.empty() || demos_file.empty() || state_files.empty())
    return usage("--prior, --demos and --states are required");
  if (!heldout_curves.empty() && heldout_dir.empty()) return usage("--heldout-curves needs --heldout-prior");
  try {
    Loaded paper = load_ensemble(prior_dir);
    DemoReader demos(demos_file);
    const DemoFileInfo& info = demos.info();
    const int dim = info.action_dim();
    const std::size_t obs_bytes = info.obs_bytes();
    std::vector<Policy> policies;
    for (const auto& [name, run] : policy_runs) policies.push_back(load_policy(name, run, info));
    // The states the prior was fitted on: its fit's train demonstrations (all of them when it
    // recorded none).
    const json fit = paper.sidecar.value("fit", json::object());
    const Frames on = read_frames(demos, indices(fit.value("train_demos", json::array())));
    json out = {{"prior", prior_dir},
                {"demonstrations", demos_file},
                {"members", paper.prior->members()},
                {"sigma", sigma},
                {"std_offset", paper.sidecar.value("config", json::object()).value("std_offset", 0.1)},
                {"demo_episodes", on.episodes.size()},
                {"rules", json::object()},
                {"state_sets", json::array()}};
    if (!policies.empty()) {
      out["policies"] = json::object();
      for (const Policy& p : policies)
        out["policies"][p.name] = {
            {"run", p.run},
            {"regulariser", p.regulariser},
            {"prior", to_string(p.rule)},
            {"sigma", p.rule == PriorRule::fixed_sigma ? json(p.sigma) : json(nullptr)},
            {"epsilon", std::isnan(p.epsilon) ? json(nullptr) : json(p.epsilon)}};
      out["policy_groups"] = {{"epsilon", epsilon}, {"stop_below_mps", stop_below}};
    }
    const long n_on = static_cast<long>(on.obs.size() / obs_bytes);
    for (PriorRule rule : kRules) {
      std::vector<float> mean, std_on;
      ask(*paper.prior, rule, sigma, on.obs.data(), obs_bytes, n_on, dim, mean, std_on);
      out["rules"][to_string(rule)] = {{"demo_states", std_summary(std_on, n_on, dim, info.action_names)}};
    }
    std::ofstream frames_out;
    if (!frames_csv.empty()) {
      frames_out.open(frames_csv);
      if (!frames_out) throw std::runtime_error(frames_csv + ": cannot be written");
      frames_out << "set,episode,frame,driver_target_speed_mps";
      for (PriorRule rule : kRules)
        frames_out << ',' << to_string(rule) << "_target_speed_mps," << to_string(rule) << "_std";
      for (const Policy& p : policies) frames_out << ',' << p.name << "_target_speed_mps," << p.name << "_kl";
      frames_out << '\n';
    }
    for (const auto& [name, file] : state_files) {
      DemoReader states(file);
      if (states.info().obs_bytes() != obs_bytes || states.info().action_dim() != dim)
        throw std::runtime_error(file + ": its observations or actions are not " + demos_file + "'s");
      const Frames off = read_frames(states, {});
      const long n_off = static_cast<long>(off.obs.size() / obs_bytes);
      json set = {{"name", name},
                  {"file", file},
                  {"demonstrator", states.info().demonstrator},
                  {"style", states.info().style},
                  {"episodes", off.episodes},
                  {"rules", json::object()}};
      // Each rule's answers on the set, asked once: the rules' summaries and the policies' KL
      // share them (a set's frames through five members take most of the probe's time).
      using Answers = std::pair<std::vector<float>, std::vector<float>>;  // mean, std
      std::map<std::pair<PriorRule, double>, Answers> answers;
      auto answer = [&](PriorRule rule, double rule_sigma) -> const Answers& {
        // Only fixed_sigma's answers depend on sigma.
        auto [it, fresh] = answers.try_emplace({rule, rule == PriorRule::fixed_sigma ? rule_sigma : 0.0});
        if (fresh)
          ask(*paper.prior, rule, rule_sigma, off.obs.data(), obs_bytes, n_off, dim, it->second.first,
              it->second.second);
        return it->second;
      };
      for (PriorRule rule : kRules) {
        const std::vector<float>& std_off = answer(rule, sigma).second;
        // Along the episodes: the std averaged over the action dimensions at each step, then over
        // the episodes still running at that step.
        std::vector<double> along_sum, along_n;
        std::size_t at = 0;
        for (long length : off.lengths) {
          if (static_cast<long>(along_sum.size()) < length) {
            along_sum.resize(static_cast<std::size_t>(length), 0.0);
            along_n.resize(static_cast<std::size_t>(length), 0.0);
          }
          for (long t = 0; t < length; ++t, ++at) {
            double sum = 0;
            for (int d = 0; d < dim; ++d) sum += std_off[at * dim + d];
            along_sum[static_cast<std::size_t>(t)] += sum / dim;
            along_n[static_cast<std::size_t>(t)] += 1;
          }
        }
        json along = json::array(), running = json::array();
        for (std::size_t t = 0; t < along_sum.size(); ++t) {
          along.push_back(along_sum[t] / along_n[t]);
          running.push_back(static_cast<int>(along_n[t]));
        }
        set["rules"][to_string(rule)] = {{"states", std_summary(std_off, n_off, dim, info.action_names)},
                                         {"along_episodes", along},
                                         {"episodes_running", running}};
      }
      // The policies on the same states, each against the prior it was trained against.
      std::vector<std::pair<std::vector<float>, std::vector<double>>> policy_frames;  // mean, KL
      if (!policies.empty()) {
        std::vector<long> all, stop, go;
        for (long i = 0; i < n_off; ++i) {
          all.push_back(i);
          (off.raw_actions[static_cast<std::size_t>(i) * dim] < stop_below ? stop : go).push_back(i);
        }
        set["policies"] = json::object();
        for (Policy& policy : policies) {
          const auto& [prior_mean, prior_std] = answer(policy.rule, policy.sigma);
          std::vector<float> mean, std;
          ask_policy(policy, off.obs.data(), obs_bytes, n_off, dim, mean, std);
          std::vector<double> kl = frame_kl(mean, std, prior_mean, prior_std, n_off, dim);
          set["policies"][policy.name] = {
              {"all", policy_group(all, kl, epsilon, mean, prior_mean, off, info)},
              {"driver_stops", policy_group(stop, kl, epsilon, mean, prior_mean, off, info)},
              {"driver_goes", policy_group(go, kl, epsilon, mean, prior_mean, off, info)}};
          if (frames_out.is_open()) policy_frames.emplace_back(std::move(mean), std::move(kl));
        }
      }
      if (frames_out.is_open()) {
        auto speed = [&](float normalised) { return target_speed_mps(normalised, info); };
        long at = 0;
        for (std::size_t e = 0; e < off.lengths.size(); ++e)
          for (long t = 0; t < off.lengths[e]; ++t, ++at) {
            const std::size_t i = static_cast<std::size_t>(at) * dim;
            frames_out << name << ',' << off.episodes[e]["index"].get<int>() << ',' << t << ','
                       << off.raw_actions[i];
            for (PriorRule rule : kRules) {
              const Answers& a = answer(rule, sigma);
              frames_out << ',' << speed(a.first[i]) << ',' << a.second[i];
            }
            for (const auto& [mean, kl] : policy_frames)
              frames_out << ',' << speed(mean[i]) << ',' << kl[static_cast<std::size_t>(at)];
            frames_out << '\n';
          }
        if (!frames_out) throw std::runtime_error(frames_csv + ": write failed");
      }
      out["state_sets"].push_back(set);
    }
    // Demonstrations the prior did not see: a fit that held some out (its sidecar lists which).
    if (!heldout_dir.empty()) {
      Loaded refit = load_ensemble(heldout_dir);
      const json rfit = refit.sidecar.value("fit", json::object());
      const std::set<int> held = indices(rfit.value("heldout_demos", json::array()));
      if (held.empty())
        throw std::runtime_error(heldout_dir + "/prior.json: its fit held no demonstration out");
      const Frames unseen = read_frames(demos, held);
      const long n = static_cast<long>(unseen.obs.size() / obs_bytes);
      out["heldout"] = {{"prior", heldout_dir},
                        {"demos", rfit["heldout_demos"]},
                        {"train_demos", rfit.value("train_demos", json::array()).size()},
                        {"frames", n},
                        {"nll", json::object()}};
      for (PriorRule rule : kRules) {
        std::vector<float> mean, std;
        ask(*refit.prior, rule, sigma, unseen.obs.data(), obs_bytes, n, dim, mean, std);
        out["heldout"]["nll"][to_string(rule)] = gaussian_nll(mean, std, unseen.actions);
      }
      if (!heldout_curves.empty()) out["heldout"]["curves"] = fit_curves(heldout_curves);
    }
    std::cout << out.dump(1) << "\n";
  } catch (const std::exception& e) {
    std::cerr << "prior_probe: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
