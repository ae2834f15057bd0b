// The three regularisers against hand computation: value-penalty terms, the policy constraint's
// actor term and multiplier step (and that lambda rises while KL > eps, falls otherwise), SAC's
// temperature step; state round trips; clear failure without a prior; loading via the host.
#include <gtest/gtest.h>

#include <cmath>

#include "configured.h"
#include "host_fixture.h"
#include "priorlab/torch/threads.h"
#include "regularisers.h"
#include "stand_in_prior.h"

using namespace priorlab;
using namespace priorlab::regularisers;

namespace {

struct Fixture {
  EnvSpec spec;
  Context ctx;
  Fixture() {
    nn::configure_threads(1);
    spec.name = "tiny";
    spec.obs_shape = {3};
    spec.action_dim = 2;
    ctx.env_spec = &spec;
    ctx.prior = std::make_shared<testkit::StandInPrior>(12, false, 2);
  }
};

// One state, two action dimensions: pi = N((0.3, -0.2), (0.5, 0.8)), pi_E = N((0, 0.1), (0.4, 1)).
PolicyBatch batch() {
  PolicyBatch b;
  b.mean = torch::tensor({{0.3f, -0.2f}}).requires_grad_(true);
  b.std = torch::tensor({{0.5f, 0.8f}}).requires_grad_(true);
  b.log_prob = torch::tensor({-1.0f}).requires_grad_(true);
  b.prior_mean = torch::tensor({{0.0f, 0.1f}});
  b.prior_std = torch::tensor({{0.4f, 1.0f}});
  return b;
}

double kl_by_hand() {
  double d[2][4] = {{0.3, 0.5, 0.0, 0.4}, {-0.2, 0.8, 0.1, 1.0}};
  double kl = 0;
  for (auto& x : d)
    kl += std::log(x[3] / x[1]) + (x[1] * x[1] + (x[0] - x[2]) * (x[0] - x[2])) / (2 * x[3] * x[3]) - 0.5;
  return kl;
}

}  // namespace

TEST(ValuePenalty, TermsAreAlphaTimesKl) {
  Fixture f;
  ValuePenalty vp(testkit::configured<ValuePenalty>(nlohmann::json{{"alpha", 0.002}}), f.ctx);
  auto b = batch();
  auto t = vp.terms(b);
  EXPECT_NEAR(t.value.item<double>(), 0.002 * kl_by_hand(), 1e-7);
  EXPECT_NEAR(t.actor.item<double>(), 0.002 * kl_by_hand(), 1e-7);
  EXPECT_FALSE(t.value.requires_grad());
  ASSERT_TRUE(t.actor.requires_grad());
  // d(alpha KL)/d m1 = alpha (m1 - m2) / s2^2 for the first dimension: 0.002 * 0.3 / 0.16
  t.actor.sum().backward();
  EXPECT_NEAR(b.mean.grad()[0][0].item<double>(), 0.002 * 0.3 / 0.16, 1e-7);
  EXPECT_FALSE(vp.squashed_policy());
}

TEST(PolicyConstraint, ActorTermAndOneMultiplierStepByHand) {
  Fixture f;
  PolicyConstraint pc(testkit::configured<PolicyConstraint>(nlohmann::json{
                          {"epsilon", 0.8}, {"initial_multiplier", 0.01}, {"lr", 3e-4}, {"beta1", 0.5}}),
                      f.ctx);
  auto t = pc.terms(batch());
  const double kl = kl_by_hand();
  EXPECT_NEAR(t.actor.item<double>(), 0.01 * (kl - 0.8), 1e-7);
  EXPECT_NEAR(t.value.item<double>(), 0.0, 0.0);
  // KL (0.53) < eps: the gradient of lambda (eps - KL) wrt log lambda is positive; Adam's first
  // step moves log lambda by -lr exactly (m_hat / sqrt(v_hat) = sign of the gradient).
  ASSERT_LT(kl, 0.8);
  pc.update(t);
  EXPECT_NEAR(pc.multiplier(), 0.01 * std::exp(-3e-4), 1e-8);
}

TEST(PolicyConstraint, MultiplierRisesWhileKlAboveEpsAndFallsOtherwise) {
  Fixture f;
  PolicyConstraint pc(testkit::configured<PolicyConstraint>(nlohmann::json{
                          {"epsilon", 0.8}, {"initial_multiplier", 0.01}, {"lr", 0.01}, {"beta1", 0.5}}),
                      f.ctx);
  RegulariserTerms above{torch::zeros({4}), torch::zeros({4}), torch::full({4}, 1.5f)};
  RegulariserTerms below{torch::zeros({4}), torch::zeros({4}), torch::full({4}, 0.2f)};
  double last = pc.multiplier();
  for (int i = 0; i < 50; ++i) {
    pc.update(above);
    EXPECT_GT(pc.multiplier(), last);
    last = pc.multiplier();
  }
  // Adam's first moment (beta1 0.5) carries the last direction for a step or two after the
  // switch; from then on lambda falls at every step, and ends below where the switch found it.
  const double at_switch = last;
  for (int i = 0; i < 50; ++i) {
    pc.update(below);
    if (i >= 3) {
      EXPECT_LT(pc.multiplier(), last) << "step " << i;
    }
    last = pc.multiplier();
  }
  EXPECT_LT(last, at_switch);
}

TEST(Entropy, TermsAndTemperatureStepByHand) {
  Fixture f;
  Entropy e(nlohmann::json{{"initial_temperature", 0.2},
                           {"learn_temperature", true},
                           {"target_entropy", nullptr},
                           {"squashed", true},
                           {"lr", 3e-4},
                           {"beta1", 0.5}},
            f.ctx);
  EXPECT_DOUBLE_EQ(e.target_entropy(), -2.0);  // -dim(A)
  EXPECT_TRUE(e.squashed_policy());
  auto b = batch();
  auto t = e.terms(b);
  EXPECT_NEAR(t.value.item<double>(), 0.2 * -1.0, 1e-7);
  EXPECT_NEAR(t.actor.item<double>(), 0.2 * -1.0, 1e-7);
  // L_T = -log T (log pi + H_target) = -log T (-1 - 2): gradient +3 wrt log T, so the first Adam
  // step lowers log T by lr (entropy 1 above the target: less temperature).
  e.update(t);
  EXPECT_NEAR(e.temperature(), 0.2 * std::exp(-3e-4), 1e-7);  // log T is float32
  // Entropy below the target (log pi = 3: entropy about -3 < -2): T rises (after Adam's momentum
  // from the first step has died down).
  RegulariserTerms low{t.value, t.actor, torch::full({1}, 3.0f)};
  double before = e.temperature();
  for (int i = 0; i < 10; ++i) e.update(low);
  EXPECT_GT(e.temperature(), before);
}

TEST(Regularisers, StateSurvivesSaveAndLoad) {
  Fixture f;
  auto dir = testkit::scratch_dir("state");
  PolicyConstraint a(testkit::configured<PolicyConstraint>(nlohmann::json::object()), f.ctx),
      b(testkit::configured<PolicyConstraint>(), f.ctx);
  RegulariserTerms above{torch::zeros({2}), torch::zeros({2}), torch::full({2}, 2.0f)};
  for (int i = 0; i < 5; ++i) a.update(above);
  a.save(dir.string());
  b.load(dir.string());
  EXPECT_DOUBLE_EQ(a.multiplier(), b.multiplier());
  a.update(above);
  b.update(above);  // the Adam moments came along too
  EXPECT_DOUBLE_EQ(a.multiplier(), b.multiplier());
  Entropy e1(testkit::configured<Entropy>(nlohmann::json::object()), f.ctx),
      e2(testkit::configured<Entropy>(), f.ctx);
  RegulariserTerms t{torch::zeros({2}), torch::zeros({2}), torch::full({2}, 0.5f)};
  for (int i = 0; i < 3; ++i) e1.update(t);
  e1.save(dir.string());
  e2.load(dir.string());
  e1.update(t);
  e2.update(t);
  EXPECT_DOUBLE_EQ(e1.temperature(), e2.temperature());
}

TEST(Regularisers, PriorRegularisersFailClearlyWithoutAPrior) {
  Fixture f;
  f.ctx.prior.reset();
  try {
    ValuePenalty vp(testkit::configured<ValuePenalty>(nlohmann::json::object()), f.ctx);
    FAIL() << "value_penalty started without a prior";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("needs an expert prior"), std::string::npos) << e.what();
  }
  EXPECT_THROW(PolicyConstraint(testkit::configured<PolicyConstraint>(nlohmann::json::object()), f.ctx),
               std::runtime_error);
  EXPECT_NO_THROW(Entropy(testkit::configured<Entropy>(nlohmann::json::object()), f.ctx));
}

// Each regulariser's settings come from its declared table: a null target entropy is derived
// from the action dimension, and a value a row refuses is named with the regulariser and key
// even when the regulariser is built directly (without the host's validation).
TEST(Regularisers, SettingsComeFromEachDeclaredTable) {
  Fixture f;
  EXPECT_DOUBLE_EQ(Entropy(nlohmann::json::object(), f.ctx).target_entropy(), -2.0);
  EXPECT_DOUBLE_EQ(Entropy(nlohmann::json{{"target_entropy", -0.5}}, f.ctx).target_entropy(), -0.5);
  auto refused = [&](auto make) {
    try {
      make();
    } catch (const UserError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(refused([&] {
              PolicyConstraint(nlohmann::json{{"lr", 0}}, f.ctx);
            }),
            "policy_constraint: lr must be > 0, not 0");
  EXPECT_EQ(refused([&] {
              ValuePenalty(nlohmann::json{{"alpha", -1}}, f.ctx);
            }),
            "value_penalty: alpha must be >= 0, not -1");
  EXPECT_EQ(refused([&] {
              Entropy(nlohmann::json{{"target_entropy", "low"}}, f.ctx);
            }),
            "entropy: target_entropy must be a number or null, not \"low\"");
  EXPECT_EQ(nlohmann::json::parse(ValuePenalty::schema())["x-priorlab-needs"], nlohmann::json({"prior"}));
}

TEST(Regularisers, LoadThroughTheHostWithoutWarnings) {
  Fixture f;
  PluginRegistry registry;
  testkit::load_build_plugins(registry);
  testkit::FailOnWarningLog log;
  f.ctx.log = &log;
  for (const char* name : {"value_penalty", "policy_constraint", "entropy"}) {
    auto r = registry.create_as<Regulariser>(ComponentKind::regulariser, nlohmann::json(name), f.ctx);
    ASSERT_TRUE(r) << name;
    auto t = r->terms(batch());
    EXPECT_TRUE(std::isfinite(t.actor.item<double>())) << name;
  }
  std::vector<SchemaError> errors;
  auto pc = registry.resolve(ComponentKind::regulariser, nlohmann::json("policy_constraint"), &errors);
  EXPECT_TRUE(errors.empty());
  EXPECT_DOUBLE_EQ(pc.config["epsilon"].get<double>(), 0.8);
  EXPECT_DOUBLE_EQ(pc.config["initial_multiplier"].get<double>(), 0.01);
  f.ctx.prior.reset();
  EXPECT_THROW(registry.create(ComponentKind::regulariser, nlohmann::json("value_penalty"), f.ctx),
               std::exception);
}
