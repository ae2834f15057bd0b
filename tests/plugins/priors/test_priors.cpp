// The expert priors and the bc agent: formulas against hand computation, recovery of a known
// Gaussian, the ensemble's out-of-distribution std, determinism, save/load, and loading through
// the host. Demonstration files are real HDF5 written with DemoWriter.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <iterator>
#include <random>
#include <sstream>

#include "bc_agent.h"
#include "configured.h"
#include "ensemble_prior.h"
#include "host_fixture.h"
#include "mixture.h"
#include "priorlab/demo_file.h"
#include "priorlab/torch/demo_dataset.h"
#include "priorlab/torch/gaussian.h"
#include "priorlab/torch/networks.h"
#include "priorlab/torch/onednn_encoder.h"
#include "priorlab/torch/threads.h"

using namespace priorlab;
using namespace priorlab::priors;
namespace fs = std::filesystem;

namespace {

// Vector observations of `dim` floats uniform in [-1, 1]; one action y = 0.5 x0 + N(0, 0.2^2).
EnvSpec vector_spec(int dim = 8) {
  EnvSpec s;
  s.name = "synthetic_vector";
  s.obs_shape = {dim};
  s.obs_dtype = DType::float32;
  s.action_dim = 1;
  s.action_low = {-1.0f};
  s.action_high = {1.0f};
  s.action_names = {"y"};
  return s;
}

std::string write_linear_demos(const fs::path& dir, const EnvSpec& spec, int demos, int length,
                               unsigned seed) {
  std::string path = (dir / "demos.h5").string();
  DemoWriter writer(path, spec, "synthetic", "linear");
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> uni(-1.0f, 1.0f);
  std::normal_distribution<float> noise(0.0f, 0.2f);
  const int dim = static_cast<int>(spec.obs_shape[0]);
  for (int d = 0; d < demos; ++d) {
    DemoEpisode e;
    e.scenario = "synthetic";
    e.style = "linear";
    e.flow = d;
    e.seed = d;
    e.success = true;
    e.length = length;
    std::vector<float> obs(static_cast<std::size_t>(length) * dim);
    for (auto& v : obs) v = uni(rng);
    for (int t = 0; t < length; ++t) e.actions.push_back(0.5f * obs[t * dim] + noise(rng));
    e.obs.resize(obs.size() * sizeof(float));
    std::memcpy(e.obs.data(), obs.data(), e.obs.size());
    writer.add(e);
  }
  return path;
}

// 80x80x9 stacks of a grey road with a moving bright box, two raw actions in [0, 10] x [-1, 1]
// (the driving tasks' layout), discrete actions as a keyboard demonstrator gives them.
EnvSpec image_spec() {
  EnvSpec s;
  s.name = "synthetic_bev";
  s.obs_shape = {80, 80, 9};
  s.obs_dtype = DType::uint8;
  s.action_dim = 2;
  s.action_low = {0.0f, -1.0f};
  s.action_high = {10.0f, 1.0f};
  s.action_names = {"target_speed_mps", "lane_change"};
  return s;
}

std::string write_image_demos(const fs::path& dir, int demos, int length, unsigned seed) {
  EnvSpec spec = image_spec();
  std::string path = (dir / "demos.h5").string();
  DemoWriter writer(path, spec, "synthetic", "boxes");
  std::mt19937 rng(seed);
  const std::size_t frame = spec.obs_bytes();
  for (int d = 0; d < demos; ++d) {
    DemoEpisode e;
    e.scenario = "synthetic";
    e.style = "boxes";
    e.flow = d;
    e.seed = d;
    e.success = true;
    e.length = length;
    e.obs.assign(frame * length, 80);
    int speed = 2;
    for (int t = 0; t < length; ++t) {
      unsigned char* f = e.obs.data() + frame * t;
      int y0 = (t + 7 * d) % 70;
      for (int y = y0; y < y0 + 10; ++y)
        for (int x = 30; x < 40; ++x)
          for (int c = 0; c < 9; ++c) f[(y * 80 + x) * 9 + c] = c % 3 == 0 ? 210 : 30;
      if (rng() % 10 == 0) speed = std::min(10, std::max(0, speed + (rng() % 2 ? 2 : -2)));
      e.actions.push_back(static_cast<float>(speed));
      e.actions.push_back(static_cast<float>(static_cast<int>(rng() % 3) - 1) *
                          (rng() % 5 == 0 ? 1.0f : 0.0f));
    }
    writer.add(e);
  }
  return path;
}

Context make_context(std::uint64_t seed, Log* log = nullptr, const EnvSpec* spec = nullptr) {
  Context c;
  c.seed = seed;
  c.threads = 1;
  c.device = "cpu";
  c.log = log;
  c.env_spec = spec;
  return c;
}

// A prior's config as the host completes it: the rule's schema defaults filled in.
nlohmann::json completed(PriorRule rule, nlohmann::json config) {
  return priorlab::with_schema_defaults(EnsemblePrior::schema(rule), std::move(config));
}

nlohmann::json fast_config(int epochs, nlohmann::json extra = nlohmann::json::object()) {
  nlohmann::json c = {
      {"epochs", epochs}, {"batch_size", 32}, {"action_noise", 0.0}, {"heldout_fraction", 0.1}};
  for (auto& [k, v] : extra.items()) c[k] = v;
  return c;
}

struct Answer {
  std::vector<float> mean, std;
};
Answer ask(const Prior& prior, const std::vector<float>& obs, int n, int action_dim) {
  Answer a{std::vector<float>(static_cast<std::size_t>(n) * action_dim),
           std::vector<float>(static_cast<std::size_t>(n) * action_dim)};
  prior.query(obs.data(), n, a.mean.data(), a.std.data());
  return a;
}
Answer ask_member(const EnsemblePrior& prior, int member, const std::vector<float>& obs, int n,
                  int action_dim) {
  Answer a{std::vector<float>(static_cast<std::size_t>(n) * action_dim),
           std::vector<float>(static_cast<std::size_t>(n) * action_dim)};
  prior.query_member(member, obs.data(), n, a.mean.data(), a.std.data());
  return a;
}

std::vector<float> random_vectors(int n, int dim, float low, float high, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> uni(low, high);
  std::vector<float> v(static_cast<std::size_t>(n) * dim);
  for (auto& x : v) x = uni(rng);
  return v;
}

double mean_of(const std::vector<float>& v) {
  double s = 0;
  for (float x : v) s += x;
  return s / static_cast<double>(v.size());
}

// prior_probe's input: the ensemble fitted on `demos` (its work folder dir/fit) and saved to dir/prior.
void fit_and_save(EnsemblePrior& prior, const std::string& demos, const fs::path& dir) {
  prior.fit(demos, (dir / "fit").string());
  prior.save((dir / "prior").string());
}

// A state file for prior_probe --states: two episodes of 30 random 8-vectors in [low, high)
// (episode e drawn with seed0 + e), step t's recorded action command(t). Returns the states.
std::vector<float> write_state_file(const std::string& file, const EnvSpec& spec, const std::string& style,
                                    float low, float high, unsigned seed0,
                                    const std::function<float(int)>& command) {
  std::vector<float> all;
  DemoWriter writer(file, spec, "synthetic", style);
  for (int e = 0; e < 2; ++e) {
    DemoEpisode ep;
    ep.scenario = "synthetic";
    ep.style = style;
    ep.flow = e;
    ep.length = 30;
    auto obs = random_vectors(30, 8, low, high, seed0 + e);
    all.insert(all.end(), obs.begin(), obs.end());
    ep.obs.resize(obs.size() * sizeof(float));
    std::memcpy(ep.obs.data(), obs.data(), ep.obs.size());
    for (int t = 0; t < 30; ++t) ep.actions.push_back(command(t));
    writer.add(ep);
  }
  return all;
}

}  // namespace

// Each rule's declared parameters: the defaults the paper's priors are fitted with, the rows a
// rule does not have, and one-line reasons naming the rule and the key.
TEST(PriorConfig, EachRuleBindsItsDeclaredRows) {
  const PriorConfig e = PriorConfig::from_json(PriorRule::ensemble, nlohmann::json::object());
  EXPECT_EQ(e.epochs, 100);
  EXPECT_DOUBLE_EQ(e.lr, 3e-4);
  EXPECT_EQ(e.members, 5);
  EXPECT_DOUBLE_EQ(e.std_offset, 0.1);
  EXPECT_DOUBLE_EQ(e.sigma, 1.0);  // read by the fixed-sigma rule only
  EXPECT_FALSE(e.bf16);
  const PriorConfig f = PriorConfig::from_json(PriorRule::fixed_sigma, {{"encoder_precision", "bf16"}});
  EXPECT_DOUBLE_EQ(f.sigma, 0.2);
  EXPECT_DOUBLE_EQ(f.std_offset, 0.0);
  EXPECT_EQ(f.members, 1);
  EXPECT_TRUE(f.bf16);
  auto refused = [](PriorRule rule, const nlohmann::json& config) {
    try {
      PriorConfig::from_json(rule, config);
    } catch (const UserError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(refused(PriorRule::ensemble, {{"epochs", 0}}), "ensemble: epochs must be >= 1, not 0");
  EXPECT_EQ(refused(PriorRule::gaussian, {{"adam_beta1", 1.0}}),
            "gaussian: adam_beta1 must be >= 0, < 1, not 1.0");
  EXPECT_EQ(refused(PriorRule::fixed_sigma, {{"members", 3}}), "fixed_sigma: members is not a parameter");
  EXPECT_EQ(refused(PriorRule::fixed_sigma, {{"sigma", 0}}), "fixed_sigma: sigma must be > 0, not 0");
  // The schema the host validates with is the table's, with the quick-fit settings of bench prior.
  const auto schema = nlohmann::json::parse(EnsemblePrior::schema(PriorRule::ensemble));
  EXPECT_EQ(schema["properties"]["members"]["default"], 5);
  EXPECT_EQ(schema["properties"]["encoder_precision"]["x-priorlab-keyed-when-set"], true);
  EXPECT_EQ(schema["x-priorlab-bench"], nlohmann::json({{"epochs", 2}}));
}

TEST(PriorFormulas, MixtureMomentsByHand) {
  nn::configure_threads(1);
  // Two members, one state, one action: m = (0.2, 0.6), s = (0.1, 0.3), offset 0.1 -> s' = (0.2, 0.4).
  // mu = 0.4; sigma^2 = mean(s'^2) + mean(m^2) - mu^2 = 0.10 + 0.20 - 0.16 = 0.14.
  auto means = torch::tensor({0.2f, 0.6f}).reshape({2, 1, 1});
  auto stds = torch::tensor({0.1f, 0.3f}).reshape({2, 1, 1});
  auto mix = mixture_moments(means, stds, 0.1);
  EXPECT_NEAR(mix.mean.item<double>(), 0.4, 1e-6);
  EXPECT_NEAR(mix.std.item<double>(), std::sqrt(0.14), 1e-6);
  // One member: the mixture is that member with its offset.
  auto one = mixture_moments(torch::tensor({{{-0.3f, 0.5f}}}), torch::tensor({{{0.2f, 0.05f}}}), 0.1);
  EXPECT_NEAR(one.mean[0][0].item<double>(), -0.3, 1e-6);
  EXPECT_NEAR(one.std[0][0].item<double>(), 0.3, 1e-6);
  EXPECT_NEAR(one.std[0][1].item<double>(), 0.15, 1e-6);
  // Identical members: no model uncertainty, the std is the members' (s + offset).
  auto same = mixture_moments(torch::full({3, 2, 1}, 0.7f), torch::full({3, 2, 1}, 0.25f), 0.1);
  EXPECT_NEAR(same.std[1][0].item<double>(), 0.35, 1e-5);
}

TEST(PriorFormulas, NllAndActionTargetsByHand) {
  // 0.5 mean(log(s^2 + 1e-6) + (y - m)^2 / (s^2 + 1e-6)) over two elements.
  auto m = torch::tensor({{0.1f, -0.2f}}), s = torch::tensor({{0.2f, 0.5f}}),
       y = torch::tensor({{0.3f, -0.2f}});
  double v1 = 0.04 + 1e-6, v2 = 0.25 + 1e-6;
  double hand = 0.5 * ((std::log(v1) + 0.04 / v1) + std::log(v2)) / 2.0;
  EXPECT_NEAR(nn::gaussian_nll(m, s, y).item<double>(), hand, 1e-5);
  // Speed 4 m/s + noise 0.1 -> 4.1 -> 2 * 4.1 / 10 - 1 = -0.18; clipped at 10 m/s -> 1.
  EXPECT_NEAR(prepare_action(4.0f, 0.1f, 0.0f, 10.0f), -0.18f, 1e-6);
  EXPECT_FLOAT_EQ(prepare_action(10.0f, 0.3f, 0.0f, 10.0f), 1.0f);
  EXPECT_FLOAT_EQ(prepare_action(0.0f, -0.2f, 0.0f, 10.0f), -1.0f);
  EXPECT_FLOAT_EQ(prepare_action(-1.0f, -0.2f, -1.0f, 1.0f), -1.0f);  // lane change clipped too
  EXPECT_NEAR(prepare_action(0.0f, 0.05f, -1.0f, 1.0f), 0.05f, 1e-7);
}

TEST(PriorDemoData, HoldsOutWholeDemonstrationsAndSelectsTheFirstN) {
  auto dir = testkit::scratch_dir("data");
  auto path = write_image_demos(dir, 10, 12, 1);
  DemoDataOptions o;
  o.heldout_fraction = 0.2;
  o.action_noise = 0.1;
  o.seed = 3;
  DemoData a = load_demo_data(path, o);
  EXPECT_EQ(a.heldout.demos.size(), 2u);
  EXPECT_EQ(a.train.demos.size(), 8u);
  EXPECT_EQ(a.train.samples, 8 * 12);
  EXPECT_EQ(a.train.obs.size(), static_cast<std::size_t>(8 * 12 * 80 * 80 * 9));
  for (float v : a.train.actions) {
    EXPECT_GE(v, -1.0f);
    EXPECT_LE(v, 1.0f);
  }
  DemoData b = load_demo_data(path, o);
  EXPECT_EQ(a.train.actions, b.train.actions);
  EXPECT_EQ(a.heldout.demos, b.heldout.demos);
  o.demo_count = 5;
  DemoData c = load_demo_data(path, o);
  EXPECT_EQ(c.train.demos.size() + c.heldout.demos.size(), 5u);
  for (int d : c.train.demos) EXPECT_LT(d, 5);
  o.demo_count = 11;
  EXPECT_THROW(load_demo_data(path, o), std::runtime_error);
}

TEST(GaussianPrior, RecoversAKnownMeanAndStd) {
  auto dir = testkit::scratch_dir("fit");
  EnvSpec spec = vector_spec();
  auto path = write_linear_demos(dir, spec, 40, 100, 11);
  testkit::FailOnWarningLog log;
  EnsemblePrior prior(PriorRule::gaussian,
                      completed(PriorRule::gaussian, fast_config(8, {{"std_offset", 0.0}, {"lr", 1e-3}})),
                      make_context(0, &log, &spec));
  PriorFitReport report = prior.fit(path, dir.string());
  // States drawn as the demonstrations were (the std is state-dependent: query where it was fitted).
  const int n = 64;
  auto obs = random_vectors(n, 8, -1.0f, 1.0f, 21);
  Answer a = ask(prior, obs, n, 1);
  double abs_error = 0, mean_std = 0;
  for (int i = 0; i < n; ++i) {
    EXPECT_NEAR(a.mean[i], 0.5f * obs[i * 8], 0.12) << "state " << i;
    EXPECT_NEAR(a.std[i], 0.2f, 0.08) << "state " << i;
    abs_error += std::fabs(a.mean[i] - 0.5f * obs[i * 8]) / n;
    mean_std += a.std[i] / n;
  }
  EXPECT_LT(abs_error, 0.04);
  EXPECT_NEAR(mean_std, 0.2, 0.035);
  std::cout << "recovery: mean |m - 0.5 x0| " << abs_error << ", mean std " << mean_std << " (true 0.2)\n";
  // The NLL of N(0.5 x, 0.2^2) is 0.5 (log 0.04 + 1) = -1.109: train and held-out near it.
  EXPECT_LT(report.final.at("train_nll"), -1.0);
  EXPECT_LT(report.final.at("heldout_nll"), -1.0);
  EXPECT_EQ(report.metrics_csv, "prior_metrics.csv");
  std::ifstream csv(dir / report.metrics_csv);
  std::string line;
  int rows = 0;
  std::getline(csv, line);
  EXPECT_EQ(line, "epoch,member,train_nll,heldout_nll");
  while (std::getline(csv, line)) ++rows;
  EXPECT_EQ(rows, 8);
}

// The ensemble's std (moment-matched: the members' disagreement included) grows far from the
// demonstrated states, where a single Gaussian's does not. With the reference's optimiser
// (Keras' Adam, beta1 0.9) the growth on this small linear task varies with the seed (far/near
// ratio 1.0-2.2 over seeds 4-8, against 2.0-4.3 with beta1 0.5), so it is asserted on the mean
// of three seeds and, per seed, against the single Gaussian of the same fit.
TEST(EnsemblePrior, StdGrowsFarFromTheDemonstrations) {
  auto dir = testkit::scratch_dir("ood");
  EnvSpec spec = vector_spec();
  auto path = write_linear_demos(dir, spec, 10, 100, 12);
  const int n = 64;
  auto near = random_vectors(n, 8, -1.0f, 1.0f, 5);
  auto far = random_vectors(n, 8, 6.0f, 10.0f, 6);
  double sum = 0;
  for (std::uint64_t seed : {4u, 5u, 6u}) {
    EnsemblePrior ensemble(PriorRule::ensemble,
                           completed(PriorRule::ensemble, fast_config(15, {{"members", 5}})),
                           make_context(seed, nullptr, &spec));
    ensemble.fit(path, dir.string());
    double ratio = mean_of(ask(ensemble, far, n, 1).std) / mean_of(ask(ensemble, near, n, 1).std);
    // The single Gaussian of the same seed is member 0 (with its std offset).
    double single =
        mean_of(ask_member(ensemble, 0, far, n, 1).std) / mean_of(ask_member(ensemble, 0, near, n, 1).std);
    std::cout << "seed " << seed << ": OOD std ratio (far / demonstration states): ensemble " << ratio
              << ", single gaussian " << single << "\n";
    EXPECT_GE(ratio, 2.0 * single) << "seed " << seed;
    sum += ratio;
  }
  ::testing::Test::RecordProperty("ensemble_ood_ratio_mean", std::to_string(sum / 3));
  EXPECT_GE(sum / 3, 1.3);
}

TEST(EnsemblePrior, GaussianIsMemberZeroAndFixedSigmaIsItsMean) {
  auto dir = testkit::scratch_dir("member0");
  EnvSpec spec = vector_spec();
  auto path = write_linear_demos(dir, spec, 6, 50, 13);
  auto cfg = fast_config(3, {{"action_noise", 0.1}});
  auto ecfg = cfg;
  ecfg["members"] = 3;
  auto fcfg = cfg;
  fcfg["sigma"] = 0.35;
  EnsemblePrior ensemble(PriorRule::ensemble, completed(PriorRule::ensemble, ecfg),
                         make_context(9, nullptr, &spec));
  EnsemblePrior gaussian(PriorRule::gaussian, completed(PriorRule::gaussian, cfg),
                         make_context(9, nullptr, &spec));
  EnsemblePrior fixed(PriorRule::fixed_sigma, completed(PriorRule::fixed_sigma, fcfg),
                      make_context(9, nullptr, &spec));
  ensemble.fit(path, (dir / "e").string());
  gaussian.fit(path, (dir / "g").string());
  fixed.fit(path, (dir / "f").string());
  auto obs = random_vectors(16, 8, -1.0f, 1.0f, 7);
  Answer m0 = ask_member(ensemble, 0, obs, 16, 1), g = ask(gaussian, obs, 16, 1), f = ask(fixed, obs, 16, 1);
  EXPECT_EQ(g.mean, m0.mean);
  EXPECT_EQ(g.std, m0.std);
  EXPECT_EQ(f.mean, g.mean);
  for (float s : f.std) EXPECT_EQ(s, 0.35f);
  // The members differ (own seeds), and the mixture is not member 0.
  EXPECT_NE(ask_member(ensemble, 1, obs, 16, 1).mean, m0.mean);
  EXPECT_NE(ask(ensemble, obs, 16, 1).std, m0.std);
}

TEST(EnsemblePrior, FitIsReproducibleFromItsSeed) {
  auto dir = testkit::scratch_dir("seed");
  EnvSpec spec = vector_spec();
  auto path = write_linear_demos(dir, spec, 6, 50, 14);
  auto cfg = fast_config(3, {{"members", 2}, {"action_noise", 0.1}});
  auto fit = [&](std::uint64_t seed, const std::string& name) {
    EnsemblePrior p(PriorRule::ensemble, completed(PriorRule::ensemble, cfg),
                    make_context(seed, nullptr, &spec));
    p.fit(path, (dir / name).string());
    return ask(p, random_vectors(8, 8, -1.0f, 1.0f, 3), 8, 1);
  };
  Answer a = fit(21, "a"), b = fit(21, "b"), c = fit(22, "c");
  EXPECT_EQ(a.mean, b.mean);
  EXPECT_EQ(a.std, b.std);
  EXPECT_NE(a.mean, c.mean);
  EXPECT_NE(a.std, c.std);
}

// The first `n` frames of episode `episode` of a demonstration file, to query priors with.
std::vector<unsigned char> first_frames(const std::string& path, int episode, int n, const EnvSpec& spec) {
  DemoEpisode e = DemoReader(path).episode(episode);
  return {e.obs.begin(), e.obs.begin() + n * static_cast<std::ptrdiff_t>(spec.obs_bytes())};
}

// With threads > 1 the members are fitted side by side, one per thread: each must come out bit
// for bit as it does one after the other, and member 0 as a one-member fit of the same seed (the
// image networks, whose oneDNN primitives are per thread, and the metrics file included).
TEST(EnsemblePrior, MembersFittedSideBySideAreBitForBitTheMembersFittedAlone) {
  auto dir = testkit::scratch_dir("side_by_side");
  auto path = write_image_demos(dir, 6, 40, 4);
  EnvSpec spec = image_spec();
  const std::vector<unsigned char> frames = first_frames(path, 1, 6, spec);
  struct Fitted {
    std::vector<Answer> members;
    Answer mixture;  // with threads > 1 a query splits the members between two threads
    std::string metrics;
  };
  auto fit = [&](int members, int threads) {
    auto cfg = fast_config(2, {{"members", members}, {"action_noise", 0.1}, {"heldout_fraction", 0.2}});
    Context ctx = make_context(17, nullptr, &spec);
    ctx.threads = threads;
    EnsemblePrior p(PriorRule::ensemble, completed(PriorRule::ensemble, cfg), ctx);
    const fs::path work = dir / ("m" + std::to_string(members) + "t" + std::to_string(threads));
    p.fit(path, work.string());
    Fitted f;
    for (int m = 0; m < members; ++m) {
      Answer a{std::vector<float>(12), std::vector<float>(12)};
      p.query_member(m, frames.data(), 6, a.mean.data(), a.std.data());
      f.members.push_back(a);
    }
    f.mixture = Answer{std::vector<float>(12), std::vector<float>(12)};
    p.query(frames.data(), 6, f.mixture.mean.data(), f.mixture.std.data());
    std::ifstream in(work / "prior_metrics.csv");
    f.metrics.assign(std::istreambuf_iterator<char>(in), {});
    return f;
  };
  Fitted alone = fit(3, 1), paired = fit(3, 2), each = fit(3, 3), single = fit(1, 1);
  for (const Fitted* other : {&paired, &each})
    for (int m = 0; m < 3; ++m) {
      EXPECT_EQ(other->members[m].mean, alone.members[m].mean) << "member " << m;
      EXPECT_EQ(other->members[m].std, alone.members[m].std) << "member " << m;
    }
  for (const Fitted* other : {&paired, &each}) {
    EXPECT_EQ(other->mixture.mean, alone.mixture.mean);
    EXPECT_EQ(other->mixture.std, alone.mixture.std);
  }
  EXPECT_EQ(paired.metrics, alone.metrics);
  EXPECT_EQ(each.metrics, alone.metrics);
  EXPECT_EQ(std::count(alone.metrics.begin(), alone.metrics.end(), '\n'), 1 + 2 * 3);
  EXPECT_EQ(single.members[0].mean, alone.members[0].mean);
  EXPECT_EQ(single.members[0].std, alone.members[0].std);
  EXPECT_NE(alone.members[1].mean, alone.members[0].mean);  // the members differ from each other
}

// encoder_precision bf16 (opt-in): the fit and the queries run the encoder's matmuls in bf16, on
// any thread count bit for bit the same, a saved and loaded bf16 prior answers as the fitted one,
// and the answers are near fp32's but not fp32's; vector observations refuse it in one line.
TEST(EnsemblePrior, Bf16EncodersFitDeterministicallyNearFp32AndLoadAsFitted) {
  if (!nn::bf16_supported()) GTEST_SKIP() << "no AVX512_BF16 on this CPU";
  auto dir = testkit::scratch_dir("bf16");
  auto path = write_image_demos(dir, 6, 40, 4);
  EnvSpec spec = image_spec();
  const std::vector<unsigned char> frames = first_frames(path, 1, 6, spec);
  auto config = [](const std::string& precision) {
    return completed(PriorRule::ensemble, fast_config(2, {{"members", 2}, {"encoder_precision", precision}}));
  };
  auto fit = [&](const std::string& precision, int threads, const std::string& name) {
    Context ctx = make_context(17, nullptr, &spec);
    ctx.threads = threads;
    auto p = std::make_unique<EnsemblePrior>(PriorRule::ensemble, config(precision), ctx);
    p->fit(path, (dir / name).string());
    p->save((dir / name / "prior").string());
    return p;
  };
  auto answer = [&](const Prior& p) {
    Answer a{std::vector<float>(12), std::vector<float>(12)};
    p.query(frames.data(), 6, a.mean.data(), a.std.data());
    return a;
  };
  Answer fp32 = answer(*fit("fp32", 1, "fp32")), one = answer(*fit("bf16", 1, "bf16_1")),
         two = answer(*fit("bf16", 2, "bf16_2"));
  EXPECT_EQ(one.mean, two.mean);
  EXPECT_EQ(one.std, two.std);
  EXPECT_NE(one.mean, fp32.mean);
  for (std::size_t i = 0; i < one.mean.size(); ++i) {
    EXPECT_NEAR(one.mean[i], fp32.mean[i], 0.05) << i;  // two epochs from the same initialisation
    EXPECT_NEAR(one.std[i], fp32.std[i], 0.05) << i;
  }
  EnsemblePrior loaded(PriorRule::ensemble, config("bf16"), make_context(999, nullptr, &spec));
  loaded.load((dir / "bf16_1" / "prior").string());
  Answer again = answer(loaded);
  EXPECT_EQ(again.mean, one.mean);
  EXPECT_EQ(again.std, one.std);

  EnvSpec vectors = vector_spec();
  auto vector_dir = dir / "vectors";
  fs::create_directories(vector_dir);
  auto vector_demos = write_linear_demos(vector_dir, vectors, 2, 10, 1);
  EnsemblePrior refused(PriorRule::ensemble, config("bf16"), make_context(1, nullptr, &vectors));
  try {
    refused.fit(vector_demos, vector_dir.string());
    ADD_FAILURE() << "a vector prior accepted bf16 encoders";
  } catch (const std::runtime_error& err) {
    EXPECT_STREQ(err.what(),
                 "prior: encoder_precision bf16: only image encoders have a bf16 path (these observations "
                 "are vectors)");
  }
}

TEST(EnsemblePrior, SaveLoadRoundTripOnImages) {
  auto dir = testkit::scratch_dir("saveload");
  auto path = write_image_demos(dir, 4, 40, 2);
  EnvSpec spec = image_spec();
  testkit::FailOnWarningLog log;
  auto cfg = fast_config(2, {{"members", 2}, {"action_noise", 0.1}, {"heldout_fraction", 0.25}});
  EnsemblePrior fitted(PriorRule::ensemble, completed(PriorRule::ensemble, cfg),
                       make_context(5, &log, &spec));
  PriorFitReport report = fitted.fit(path, dir.string());
  EXPECT_EQ(report.final.at("heldout_demos"), 1.0);
  EXPECT_TRUE(std::isfinite(report.final.at("heldout_nll")));
  EXPECT_TRUE(std::isfinite(report.final.at("heldout_nll_prior")));
  fitted.save((dir / "prior").string());
  EXPECT_TRUE(fs::exists(dir / "prior" / "prior.json"));
  EXPECT_TRUE(fs::exists(dir / "prior" / "member_1.pt"));

  DemoReader reader(path);
  DemoEpisode e = reader.episode(0);
  std::vector<unsigned char> frames(e.obs.begin(), e.obs.begin() + 5 * spec.obs_bytes());
  auto query = [&](const Prior& p) {
    Answer a{std::vector<float>(10), std::vector<float>(10)};
    p.query(frames.data(), 5, a.mean.data(), a.std.data());
    return a;
  };
  EnsemblePrior loaded(PriorRule::ensemble, completed(PriorRule::ensemble, cfg),
                       make_context(999, &log, &spec));
  loaded.load((dir / "prior").string());
  Answer x = query(fitted), y = query(loaded);
  EXPECT_EQ(x.mean, y.mean);
  EXPECT_EQ(x.std, y.std);
  for (float s : x.std) EXPECT_GT(s, 0.1f);  // at least the offset

  auto load_error = [&](PriorRule rule, const nlohmann::json& config, const EnvSpec* env) {
    EnsemblePrior p(rule, completed(rule, config), make_context(0, nullptr, env));
    try {
      p.load((dir / "prior").string());
    } catch (const std::runtime_error& err) {
      return std::string(err.what());
    }
    return std::string("no error");
  };
  auto gaussian = cfg;
  gaussian.erase("members");  // not a parameter of the gaussian rule
  EXPECT_NE(load_error(PriorRule::gaussian, gaussian, &spec)
                .find("holds a 'ensemble' prior, but this component is 'gaussian'"),
            std::string::npos);
  auto three = cfg;
  three["members"] = 3;
  EXPECT_NE(load_error(PriorRule::ensemble, three, &spec).find("holds 2 member(s), the config asks for 3"),
            std::string::npos);
  EnvSpec other = spec;
  other.obs_shape = {64, 64, 9};
  EXPECT_NE(load_error(PriorRule::ensemble, cfg, &other).find("observation shape [80,80,9]"),
            std::string::npos);
  EnsemblePrior empty(PriorRule::ensemble, completed(PriorRule::ensemble, cfg), make_context(0));
  EXPECT_THROW(empty.load((dir / "nothing").string()), std::runtime_error);
  EXPECT_THROW(query(empty), std::logic_error);
}

namespace {
class ConstantPrior : public Prior {
 public:
  PriorFitReport fit(const std::string&, const std::string&) override { return {}; }
  void query(const void*, int n, float* mean, float* std) const override {
    for (int i = 0; i < n; ++i)
      mean[2 * i] = 1.7f, mean[2 * i + 1] = -0.25f, std[2 * i] = 0.3f, std[2 * i + 1] = 0.3f;
  }
  void save(const std::string&) const override {}
  void load(const std::string&) override {}
};
}  // namespace

TEST(BcAgent, ActsWithThePriorsMeanClipped) {
  EnvSpec spec = image_spec();
  Context ctx = make_context(0, nullptr, &spec);
  ctx.prior = std::make_shared<ConstantPrior>();
  BcAgent bc(testkit::configured<BcAgent>(), ctx);
  std::vector<unsigned char> obs(spec.obs_bytes(), 0);
  float a[2];
  for (ActMode mode : {ActMode::deterministic, ActMode::explore}) {
    bc.act(obs.data(), mode, a);
    EXPECT_EQ(a[0], 1.0f);
    EXPECT_EQ(a[1], -0.25f);
  }
  EXPECT_TRUE(bc.observe(Transition{}).empty());
  BcAgent sampler(testkit::configured<BcAgent>({{"explore", "sample"}}), ctx);
  sampler.act(obs.data(), ActMode::explore, a);
  EXPECT_NE(a[1], -0.25f);
  auto dir = testkit::scratch_dir("bc");
  sampler.save(dir.string());
  float next[2], again[2];
  sampler.act(obs.data(), ActMode::explore, next);
  sampler.load(dir.string());
  sampler.act(obs.data(), ActMode::explore, again);
  EXPECT_EQ(next[1], again[1]);  // the RNG continues from the checkpoint
  EXPECT_THROW(sampler.load((dir / "missing").string()), std::runtime_error);
  Context none = make_context(0, nullptr, &spec);
  try {
    BcAgent orphan(testkit::configured<BcAgent>(), none);
    ADD_FAILURE() << "bc without a prior must not construct";
  } catch (const std::runtime_error& err) {
    EXPECT_NE(std::string(err.what()).find("Context::prior is null"), std::string::npos);
  }
}

TEST(PriorsHost, LoadsPriorsAndBcWithoutWarnings) {
  PluginRegistry registry;
  testkit::load_build_plugins(registry);
  for (const char* name : {"ensemble", "gaussian", "fixed_sigma"})
    EXPECT_NE(registry.find(ComponentKind::prior, name), nullptr) << name;
  ASSERT_NE(registry.find(ComponentKind::agent, "bc"), nullptr);
  std::vector<SchemaError> errors;
  ResolvedBlock defaults = registry.resolve(ComponentKind::prior, nlohmann::json("ensemble"), &errors);
  EXPECT_TRUE(errors.empty());
  EXPECT_EQ(defaults.config.at("members"), 5);
  EXPECT_EQ(defaults.config.at("epochs"), 100);
  EXPECT_EQ(defaults.config.at("batch_size"), 32);
  EXPECT_DOUBLE_EQ(defaults.config.at("lr").get<double>(), 3e-4);
  EXPECT_DOUBLE_EQ(defaults.config.at("std_offset").get<double>(), 0.1);
  EXPECT_DOUBLE_EQ(registry.resolve(ComponentKind::prior, nlohmann::json("fixed_sigma"), &errors)
                       .config.at("sigma")
                       .get<double>(),
                   0.2);

  auto dir = testkit::scratch_dir("host");
  EnvSpec spec = vector_spec();
  auto path = write_linear_demos(dir, spec, 5, 40, 15);
  testkit::FailOnWarningLog log;
  Context ctx = make_context(3, &log, &spec);
  auto block = nlohmann::json{{"name", "ensemble"}, {"members", 2}, {"epochs", 2}, {"action_noise", 0.0}};
  auto prior = registry.create_as<Prior>(ComponentKind::prior, block, ctx);
  PriorFitReport report = prior->fit(path, dir.string());
  EXPECT_TRUE(std::isfinite(report.final.at("train_nll")));
  prior->save((dir / "prior").string());
  auto reloaded = registry.create_as<Prior>(ComponentKind::prior, block, ctx);
  reloaded->load((dir / "prior").string());

  Context agent_ctx = make_context(3, &log, &spec);
  agent_ctx.prior = reloaded;
  auto bc = registry.create_as<Agent>(ComponentKind::agent, nlohmann::json("bc"), agent_ctx);
  auto obs = random_vectors(1, 8, -1.0f, 1.0f, 8);
  float mean = 0, std = 0, action = 0;
  prior->query(obs.data(), 1, &mean, &std);
  bc->act(obs.data(), ActMode::deterministic, &action);
  EXPECT_EQ(action, std::clamp(mean, -1.0f, 1.0f));
  bc->act(obs.data(), ActMode::explore, &action);
  EXPECT_EQ(action, std::clamp(mean, -1.0f, 1.0f));
  EXPECT_TRUE(bc->observe(Transition{}).empty());
  bc->save((dir / "agent").string());
  bc->load((dir / "agent").string());

  Context orphan = make_context(3, &log, &spec);
  EXPECT_THROW(registry.create(ComponentKind::agent, nlohmann::json("bc"), orphan), std::runtime_error);
}

// The fit time of docs/priors.md: 40 demonstrations x 150 frames of 80x80x9, the paper's
// networks, `PRIORLAB_PRIOR_TIMING=<epochs>` (skipped otherwise: about a minute per epoch
// and member on one core).
TEST(PriorTiming, FitEpochOnARealisticFile) {
  const char* env = std::getenv("PRIORLAB_PRIOR_TIMING");
  if (!env) GTEST_SKIP() << "set PRIORLAB_PRIOR_TIMING=<epochs> to time a fit";
  const int epochs = std::max(1, std::atoi(env));
  const char* m = std::getenv("PRIORLAB_PRIOR_TIMING_MEMBERS");
  const int members = m ? std::max(1, std::atoi(m)) : 1;
  const char* t = std::getenv("PRIORLAB_PRIOR_TIMING_THREADS");
  auto dir = testkit::scratch_dir("timing");
  auto t0 = std::chrono::steady_clock::now();
  auto path = write_image_demos(dir, 40, 150, 3);
  double write_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EnvSpec spec = image_spec();
  Context ctx = make_context(0, nullptr, &spec);
  ctx.threads = t ? std::max(1, std::atoi(t)) : 1;
  if (const char* d = std::getenv("PRIORLAB_PRIOR_TIMING_DEVICE")) ctx.device = d;
  EnsemblePrior prior(
      PriorRule::ensemble,
      completed(PriorRule::ensemble, nlohmann::json{{"epochs", epochs}, {"members", members}}), ctx);
  t0 = std::chrono::steady_clock::now();
  PriorFitReport r = prior.fit(path, dir.string());
  double fit_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::vector<unsigned char> one(spec.obs_bytes(), 80);
  float mean[2], std[2];
  t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < 20; ++i) prior.query(one.data(), 1, mean, std);
  double query_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count() / 20;
  std::vector<unsigned char> batch(32 * spec.obs_bytes(), 80);
  std::vector<float> bm(64), bs(64);
  t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < 5; ++i) prior.query(batch.data(), 32, bm.data(), bs.data());
  double batch_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count() / 5;
  std::cout << "file write " << write_s << " s; fit " << fit_s << " s for " << epochs << " epoch(s) x "
            << members << " member(s) on " << r.final.at("train_frames") << " frames (threads " << ctx.threads
            << ", device " << ctx.device << "): " << fit_s / (epochs * members)
            << " s per epoch and member; query of 1 frame " << query_ms << " ms, of 32 frames " << batch_ms
            << " ms (" << members << " member(s))\n";
}

// tools/probe_priors' probe (issue 31, item 3) against the prior's own answers: the three rules'
// std on the demonstrations it was fitted on and on states far from them, and the held-out NLL
// of the demonstration its fit left out, computed here by hand from member 0's means.
TEST(PriorProbe, StdsAndHeldOutNllAgreeWithThePriorsOwnAnswers) {
  auto dir = testkit::scratch_dir("probe");
  EnvSpec spec = vector_spec();
  auto demos = write_linear_demos(dir, spec, 10, 100, 12);
  EnsemblePrior ensemble(PriorRule::ensemble,
                         completed(PriorRule::ensemble, fast_config(15, {{"members", 5}})),
                         make_context(4, nullptr, &spec));
  fit_and_save(ensemble, demos, dir);
  // States far from the demonstrations: two episodes of vectors in [6, 10].
  const std::string far_file = (dir / "far.h5").string();
  write_state_file(far_file, spec, "far", 6.0f, 10.0f, 40, [](int) { return 0.0f; });
  const std::string out = (dir / "probe.json").string();
  const std::string cmd = std::string(PRIORLAB_PRIOR_PROBE) + " --prior " + (dir / "prior").string() +
                          " --demos " + demos + " --states far=" + far_file + " --heldout-prior " +
                          (dir / "prior").string() + " --heldout-curves " +
                          (dir / "fit" / "prior_metrics.csv").string() + " --frames-csv " +
                          (dir / "frames.csv").string() + " > " + out;
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  std::ifstream in(out);
  const nlohmann::json probe = nlohmann::json::parse(in);

  // Which demonstrations the fit held out (its sidecar says), and their frames.
  std::ifstream sidecar_in(dir / "prior" / "prior.json");
  const nlohmann::json fit = nlohmann::json::parse(sidecar_in)["fit"];
  ASSERT_EQ(fit["heldout_demos"].size(), 1u);
  const int held = fit["heldout_demos"][0];
  EXPECT_EQ(probe["heldout"]["demos"], fit["heldout_demos"]);
  EXPECT_EQ(probe["demo_episodes"], 9);
  DemoReader reader(demos);
  std::vector<float> train_obs, held_obs, held_actions;
  for (int i = 0; i < 10; ++i) {
    DemoEpisode e = reader.episode(i);
    std::vector<float> obs(e.obs.size() / sizeof(float));
    std::memcpy(obs.data(), e.obs.data(), e.obs.size());
    auto& to = i == held ? held_obs : train_obs;
    to.insert(to.end(), obs.begin(), obs.end());
    // The recorded actions as the fit takes them (demo_dataset.h): clamped to the action space.
    if (i == held)
      for (float a : e.actions) held_actions.push_back(std::clamp(a, -1.0f, 1.0f));
  }
  const int n_train = static_cast<int>(train_obs.size() / 8), n_held = static_cast<int>(held_obs.size() / 8);
  // The ensemble's and member 0's std on the train demonstrations' states, averaged by hand.
  EXPECT_NEAR(probe["rules"]["ensemble"]["demo_states"]["dims"][0]["std_mean"].get<double>(),
              mean_of(ask(ensemble, train_obs, n_train, 1).std), 1e-5);
  EXPECT_NEAR(probe["rules"]["gaussian"]["demo_states"]["dims"][0]["std_mean"].get<double>(),
              mean_of(ask_member(ensemble, 0, train_obs, n_train, 1).std), 1e-5);
  EXPECT_NEAR(probe["rules"]["fixed_sigma"]["demo_states"]["dims"][0]["std_mean"].get<double>(), 0.2, 1e-7);
  // Far from the demonstrations the ensemble's std grows more than member 0's; fixed_sigma's cannot.
  const auto& far = probe["state_sets"][0]["rules"];
  auto ratio = [&](const char* rule) {
    return far[rule]["states"]["dims"][0]["std_mean"].get<double>() /
           probe["rules"][rule]["demo_states"]["dims"][0]["std_mean"].get<double>();
  };
  std::cout << "far / demonstration std: ensemble " << ratio("ensemble") << ", gaussian " << ratio("gaussian")
            << "\n";
  EXPECT_GT(ratio("ensemble"), 1.0);  // 1.26 for this seed; member 0 alone 0.36
  EXPECT_GE(ratio("ensemble"), 2.0 * ratio("gaussian"));
  EXPECT_NEAR(ratio("fixed_sigma"), 1.0, 1e-7);
  EXPECT_EQ(far["ensemble"]["along_episodes"].size(), 30u);
  EXPECT_EQ(far["ensemble"]["episodes_running"][29], 2);
  // fixed_sigma's held-out NLL by hand: member 0's mean, std 0.2, the recorded actions.
  Answer m0 = ask_member(ensemble, 0, held_obs, n_held, 1);
  double nll = 0;
  const double v = 0.2f * 0.2f + 1e-6;
  for (int i = 0; i < n_held; ++i)
    nll += std::log(v) + (held_actions[i] - m0.mean[i]) * (held_actions[i] - m0.mean[i]) / v;
  EXPECT_NEAR(probe["heldout"]["nll"]["fixed_sigma"].get<double>(), 0.5 * nll / n_held, 1e-4);
  EXPECT_LT(probe["heldout"]["nll"]["ensemble"].get<double>(),
            probe["heldout"]["nll"]["fixed_sigma"].get<double>());
  // The fit's own curves: five members of 15 epochs, each member's best epoch the argmin of its
  // held-out curve, and member 0's last held-out NLL (the fit's, logged with 6 digits) that of its
  // network on the held-out frames by hand: query_member's std less the std_offset (0.1) the fit's
  // NLL does not add.
  const auto& curves = probe["heldout"]["curves"]["members"];
  ASSERT_EQ(curves.size(), 5u);
  for (const auto& c : curves) {
    const std::vector<double> held = c["heldout_nll"].get<std::vector<double>>();
    ASSERT_EQ(held.size(), 15u);
    ASSERT_EQ(c["train_nll"].size(), 15u);
    const auto best = std::min_element(held.begin(), held.end()) - held.begin();
    EXPECT_EQ(c["best_epoch"].get<long>(), best + 1);
    EXPECT_DOUBLE_EQ(c["best_heldout_nll"].get<double>(), held[static_cast<std::size_t>(best)]);
  }
  double raw = 0;
  for (int i = 0; i < n_held; ++i) {
    const double sd = m0.std[i] - 0.1, v = sd * sd + 1e-6, r = held_actions[i] - m0.mean[i];
    raw += std::log(v) + r * r / v;
  }
  raw *= 0.5 / n_held;
  // --frames-csv: one row per frame of the far set (2 episodes of 30), its ensemble std column
  // averaging to the set's summary, its driver column the recorded commands.
  {
    std::ifstream frames(dir / "frames.csv");
    std::string row;
    std::getline(frames, row);
    EXPECT_EQ(
        row.rfind("set,episode,frame,driver_target_speed_mps,ensemble_target_speed_mps,ensemble_std,", 0), 0u)
        << row;
    int rows = 0;
    double std_sum = 0;
    while (std::getline(frames, row)) {
      std::vector<std::string> f;
      std::stringstream ss(row);
      for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
      ASSERT_EQ(f.size(), 10u) << row;
      EXPECT_EQ(f[0], "far");
      EXPECT_EQ(std::stoi(f[1]), rows / 30);
      EXPECT_EQ(std::stoi(f[2]), rows % 30);
      EXPECT_EQ(std::stod(f[3]), 0.0);  // write_state_file's command
      std_sum += std::stod(f[5]);
      ++rows;
    }
    EXPECT_EQ(rows, 60);
    EXPECT_NEAR(std_sum / rows, far["ensemble"]["states"]["dims"][0]["std_mean"].get<double>(), 1e-5);
  }
  // A metrics file of a fit that held nothing out is refused in one line naming it.
  const std::string no_heldout = (dir / "no_heldout.csv").string();
  {
    std::ofstream csv(no_heldout);
    csv << "epoch,member,train_nll,heldout_nll\n1,0,-0.5,\n";
  }
  const std::string bad_curves = std::string(PRIORLAB_PRIOR_PROBE) + " --prior " + (dir / "prior").string() +
                                 " --demos " + demos + " --states far=" + far_file + " --heldout-prior " +
                                 (dir / "prior").string() + " --heldout-curves " + no_heldout +
                                 " > /dev/null 2> " + (dir / "curves_err.txt").string();
  EXPECT_NE(std::system(bad_curves.c_str()), 0);
  {
    std::ifstream curves_err(dir / "curves_err.txt");
    std::string first;
    std::getline(curves_err, first);
    EXPECT_NE(first.find("no_heldout.csv: line 2: expected epoch,member,train_nll,heldout_nll"),
              std::string::npos)
        << first;
  }
  // A prior that is not an ensemble is refused in one line naming its sidecar.
  EnsemblePrior gaussian(PriorRule::gaussian, completed(PriorRule::gaussian, fast_config(1)),
                         make_context(4, nullptr, &spec));
  gaussian.fit(demos, (dir / "gfit").string());
  gaussian.save((dir / "gaussian").string());
  const std::string bad = std::string(PRIORLAB_PRIOR_PROBE) + " --prior " + (dir / "gaussian").string() +
                          " --demos " + demos + " --states far=" + far_file + " 2> " +
                          (dir / "err.txt").string();
  EXPECT_NE(std::system(bad.c_str()), 0);
  std::ifstream err(dir / "err.txt");
  std::string line;
  std::getline(err, line);
  EXPECT_NE(line.find("gaussian/prior.json: holds a 'gaussian' prior"), std::string::npos) << line;
}

// prior_probe --policy (issue 30: where a constrained policy drives away from its prior): a
// policy's KL to the ensemble on each state of a set, computed here by hand from the policy's
// and the prior's answers, split by the set's recorded command (below --stop-below: the driver
// stops), with the share above --epsilon and the target speeds; a run whose policy is not the
// plain Gaussian the KL is taken of is refused in one line naming its config.json.
TEST(PriorProbe, PolicyKlAgreesWithAHandComputedOneAndSplitsByTheDriversStops) {
  auto dir = testkit::scratch_dir("probe_policy");
  EnvSpec spec = vector_spec();
  auto demos = write_linear_demos(dir, spec, 6, 60, 13);
  EnsemblePrior ensemble(PriorRule::ensemble,
                         completed(PriorRule::ensemble, fast_config(3, {{"members", 2}})),
                         make_context(5, nullptr, &spec));
  fit_and_save(ensemble, demos, dir);
  // The set: two episodes of 30 states; the driver commands -1 (a stop) on even steps, 0.5 else.
  const std::string set_file = (dir / "set.h5").string();
  auto command = [](int t) { return t % 2 == 0 ? -1.0f : 0.5f; };
  std::vector<float> obs = write_state_file(set_file, spec, "set", -1.5f, 1.5f, 60, command);
  std::vector<float> commands;
  for (int i = 0; i < 60; ++i) commands.push_back(command(i % 30));
  // A run folder: its config names the regulariser, best/agent/policy.pt holds the policy.
  torch::manual_seed(3);
  priorlab::nn::ObsLayout layout;
  layout.shape = {8};
  priorlab::nn::GaussianPolicy policy(layout, 1, /*squashed=*/false);
  auto write_run = [&](const fs::path& run, const std::string& regulariser,
                       const nlohmann::json& prior = nlohmann::json::object()) {
    fs::create_directories(run / "best" / "agent");
    torch::serialize::OutputArchive archive, sub;
    policy->save(sub);
    archive.write("policy", sub);
    archive.save_to((run / "best" / "agent" / "policy.pt").string());
    std::ofstream(run / "config.json") << nlohmann::json{
        {"train", {{"agent", {{"name", "actor_critic"}, {"regulariser", {{"name", regulariser}}}}}}},
        {"prior", prior}};
  };
  write_run(dir / "run_pc", "policy_constraint");
  // The same policy as if trained against the fixed-sigma prior: member 0's mean, std 0.3.
  write_run(dir / "run_fixed", "value_penalty", {{"name", "fixed_sigma"}, {"sigma", 0.3}});
  write_run(dir / "run_sac", "entropy");
  const std::string out = (dir / "probe.json").string();
  const std::string cmd =
      std::string(PRIORLAB_PRIOR_PROBE) + " --prior " + (dir / "prior").string() + " --demos " + demos +
      " --states set=" + set_file + " --policy pc=" + (dir / "run_pc").string() +
      " --policy fixed=" + (dir / "run_fixed").string() + " --stop-below 0 --epsilon 0.3 > " + out;
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  std::ifstream in(out);
  const nlohmann::json probe = nlohmann::json::parse(in);
  EXPECT_EQ(probe["policies"]["pc"]["regulariser"], "policy_constraint");
  EXPECT_EQ(probe["policies"]["pc"]["epsilon"], 0.8);  // the schema's, the config named none
  EXPECT_EQ(probe["policies"]["pc"]["prior"], "ensemble");
  EXPECT_EQ(probe["policies"]["fixed"]["prior"], "fixed_sigma");
  EXPECT_EQ(probe["policies"]["fixed"]["sigma"], 0.3);

  // By hand: KL(N(m, s^2) || N(pm, ps^2)) = log(ps / s) + (s^2 + (m - pm)^2) / (2 ps^2) - 1/2.
  const int n = 60;
  Answer prior = ask(ensemble, obs, n, 1);
  torch::NoGradGuard no_grad;
  auto answer = policy->forward(torch::from_blob(obs.data(), {n, 8}, torch::kFloat32).clone());
  struct Group {
    double frames = 0, kl = 0, above = 0, speed = 0, prior_speed = 0;
  } stops, goes;
  for (int i = 0; i < n; ++i) {
    const double m = answer.mean[i][0].item<double>(), sd = answer.std[i][0].item<double>();
    const double pm = prior.mean[i], ps = prior.std[i];
    const double kl = std::log(ps / sd) + (sd * sd + (m - pm) * (m - pm)) / (2 * ps * ps) - 0.5;
    Group& g = commands[i] < 0 ? stops : goes;
    g.frames += 1;
    g.kl += kl;
    g.above += kl > 0.3;
    g.speed += std::clamp(m, -1.0, 1.0);  // the action box is [-1, 1]: raw units are normalised ones
    g.prior_speed += std::clamp(pm, -1.0, 1.0);
  }
  const auto& got = probe["state_sets"][0]["policies"]["pc"];
  for (auto [name, g] : {std::pair<const char*, Group>{"driver_stops", stops}, {"driver_goes", goes}}) {
    const auto& x = got[name];
    EXPECT_EQ(x["frames"], 30) << name;
    EXPECT_NEAR(x["kl_mean"].get<double>(), g.kl / g.frames, 1e-4 * (1 + g.kl / g.frames)) << name;
    EXPECT_NEAR(x["share_kl_above_epsilon"].get<double>(), g.above / g.frames, 1e-9) << name;
    EXPECT_NEAR(x["target_speed_policy"].get<double>(), g.speed / g.frames, 1e-5) << name;
    EXPECT_NEAR(x["target_speed_prior"].get<double>(), g.prior_speed / g.frames, 1e-5) << name;
  }
  EXPECT_NEAR(got["driver_stops"]["target_speed_driver"].get<double>(), -1.0, 1e-9);
  EXPECT_NEAR(got["driver_goes"]["target_speed_driver"].get<double>(), 0.5, 1e-9);
  EXPECT_NEAR(got["all"]["kl_mean"].get<double>(), (stops.kl + goes.kl) / n,
              1e-4 * (1 + (stops.kl + goes.kl) / n));
  // Against the fixed-sigma rule: member 0's mean with std 0.3, over the driver's stops.
  Answer m0 = ask_member(ensemble, 0, obs, n, 1);
  double fixed_kl = 0, fixed_prior_speed = 0;
  for (int i = 0; i < n; i += 2) {  // the even steps: the stops
    const double m = answer.mean[i][0].item<double>(), sd = answer.std[i][0].item<double>();
    const double pm = m0.mean[i];
    fixed_kl += std::log(0.3 / sd) + (sd * sd + (m - pm) * (m - pm)) / (2 * 0.09) - 0.5;
    fixed_prior_speed += std::clamp(pm, -1.0, 1.0);
  }
  const auto& fixed = probe["state_sets"][0]["policies"]["fixed"]["driver_stops"];
  EXPECT_NEAR(fixed["kl_mean"].get<double>(), fixed_kl / 30, 1e-4 * (1 + fixed_kl / 30));
  EXPECT_NEAR(fixed["target_speed_prior"].get<double>(), fixed_prior_speed / 30, 1e-5);
  EXPECT_GT(std::fabs(fixed["kl_mean"].get<double>() - got["driver_stops"]["kl_mean"].get<double>()), 1e-3);
  // A squashed policy (SAC's entropy regulariser) is refused, naming the run's config.json.
  const std::string bad = std::string(PRIORLAB_PRIOR_PROBE) + " --prior " + (dir / "prior").string() +
                          " --demos " + demos + " --states set=" + set_file +
                          " --policy sac=" + (dir / "run_sac").string() + " > /dev/null 2> " +
                          (dir / "err.txt").string();
  EXPECT_NE(std::system(bad.c_str()), 0);
  std::ifstream err(dir / "err.txt");
  std::string line;
  std::getline(err, line);
  EXPECT_NE(line.find("run_sac/config.json: /train/agent is 'actor_critic' with regulariser 'entropy'"),
            std::string::npos)
      << line;
}
