// Every loss against hand computation on tiny tensors: the actor-critic's Q/V targets and actor
// loss with each regulariser, PPO's clipped surrogate and GAE on a 3-step example, GAIL's reward.
#include <gtest/gtest.h>

#include <cmath>

#include "actor_critic.h"
#include "configured.h"
#include "gail.h"
#include "ppo.h"
#include "priorlab/torch/threads.h"
#include "regularisers.h"
#include "stand_in_prior.h"

using namespace priorlab;
using namespace priorlab::agents;

namespace {

struct Tiny {
  // Two states; Q1/Q2 at the data action and at a~; V(s); V_target(s').
  torch::Tensor q1_data = torch::tensor({1.0f, 2.0f}), q2_data = torch::tensor({1.5f, 1.0f});
  torch::Tensor q1_pi = torch::tensor({0.5f, 3.0f}), q2_pi = torch::tensor({0.7f, 2.0f});
  torch::Tensor v = torch::tensor({0.2f, 0.4f}), v_next = torch::tensor({1.0f, 2.0f});
  torch::Tensor reward = torch::tensor({0.1f, -0.5f}), terminated = torch::tensor({0.0f, 1.0f});
  // pi = N(0.4, 1), N(1, 0.5); pi_E = N(0, 1), N(0, 0.5): KL = 0.4^2/2 = 0.08 and 1/(2 * 0.25) = 2.
  PolicyBatch batch() const {
    return {torch::tensor({{0.4f}, {1.0f}}), torch::tensor({{1.0f}, {0.5f}}), torch::tensor({-1.0f, 0.5f}),
            torch::tensor({{0.0f}, {0.0f}}), torch::tensor({{1.0f}, {0.5f}})};
  }
  EnvSpec spec;
  Context ctx;
  Tiny() {
    nn::configure_threads(1);
    spec.obs_shape = {3};
    spec.action_dim = 1;
    ctx.env_spec = &spec;
    ctx.prior = std::make_shared<testkit::StandInPrior>(12, false, 1);
  }
};

double sq(double x) { return x * x; }

void expect_q_loss(const ActorCriticLosses& l) {
  // y = (0.1 + 0.99 * 1.0, -0.5) = (1.09, -0.5): the second transition is terminal.
  EXPECT_NEAR(l.q_target[0].item<double>(), 1.09, 1e-6);
  EXPECT_NEAR(l.q_target[1].item<double>(), -0.5, 1e-6);
  // Plain means of squared errors (no 1/2 factor), one per Q network, summed.
  double q = (sq(1.0 - 1.09) + sq(2.0 + 0.5)) / 2 + (sq(1.5 - 1.09) + sq(1.0 + 0.5)) / 2;
  EXPECT_NEAR(l.q_loss.item<double>(), q, 1e-5);
}

}  // namespace

TEST(ActorCriticLoss, ValuePenaltyVTargetAndActorLossByHand) {
  Tiny t;
  regularisers::ValuePenalty vp(
      testkit::configured<regularisers::ValuePenalty>(nlohmann::json{{"alpha", 0.002}}), t.ctx);
  auto l = actor_critic_losses(t.q1_data, t.q2_data, t.q1_pi, t.q2_pi, t.v, t.v_next, t.reward, t.terminated,
                               vp.terms(t.batch()), 0.99);
  expect_q_loss(l);
  // V_hat = min(Q1, Q2)(s, a~) - alpha KL = (0.5 - 0.002 * 0.08, 2.0 - 0.002 * 2)
  EXPECT_NEAR(l.v_target[0].item<double>(), 0.5 - 0.00016, 1e-6);
  EXPECT_NEAR(l.v_target[1].item<double>(), 2.0 - 0.004, 1e-6);
  EXPECT_NEAR(l.v_loss.item<double>(), (sq(0.2 - 0.49984) + sq(0.4 - 1.996)) / 2, 1e-6);
  // L_pi = mean(alpha KL - minQ) = ((0.00016 - 0.5) + (0.004 - 2.0)) / 2
  EXPECT_NEAR(l.actor_loss.item<double>(), ((0.00016 - 0.5) + (0.004 - 2.0)) / 2, 1e-6);
}

TEST(ActorCriticLoss, PolicyConstraintActorLossByHand) {
  Tiny t;
  regularisers::PolicyConstraint pc(testkit::configured<regularisers::PolicyConstraint>(
                                        nlohmann::json{{"epsilon", 0.8}, {"initial_multiplier", 0.01}}),
                                    t.ctx);
  auto l = actor_critic_losses(t.q1_data, t.q2_data, t.q1_pi, t.q2_pi, t.v, t.v_next, t.reward, t.terminated,
                               pc.terms(t.batch()), 0.99);
  expect_q_loss(l);
  EXPECT_NEAR(l.v_target[0].item<double>(), 0.5, 1e-6);  // no KL in the V target
  EXPECT_NEAR(l.v_target[1].item<double>(), 2.0, 1e-6);
  // L_pi = mean(lambda (KL - eps) - minQ) = ((0.01 (0.08 - 0.8) - 0.5) + (0.01 (2 - 0.8) - 2)) / 2
  EXPECT_NEAR(l.actor_loss.item<double>(), ((0.01 * (0.08 - 0.8) - 0.5) + (0.01 * 1.2 - 2.0)) / 2, 1e-6);
}

TEST(ActorCriticLoss, SacVTargetAndActorLossByHand) {
  Tiny t;
  regularisers::Entropy e(
      testkit::configured<regularisers::Entropy>(nlohmann::json{{"initial_temperature", 0.2}}), t.ctx);
  auto l = actor_critic_losses(t.q1_data, t.q2_data, t.q1_pi, t.q2_pi, t.v, t.v_next, t.reward, t.terminated,
                               e.terms(t.batch()), 0.99);
  // V_hat = minQ - T log pi = (0.5 + 0.2, 2.0 - 0.1); L_pi = mean(T log pi - minQ)
  EXPECT_NEAR(l.v_target[0].item<double>(), 0.7, 1e-6);
  EXPECT_NEAR(l.v_target[1].item<double>(), 1.9, 1e-6);
  EXPECT_NEAR(l.actor_loss.item<double>(), ((-0.2 - 0.5) + (0.1 - 2.0)) / 2, 1e-6);
}

TEST(PpoLoss, ClippedSurrogateByHand) {
  auto logp = torch::tensor({0.0f, std::log(1.5f), std::log(0.5f)}), old = torch::zeros({3});
  auto adv = torch::tensor({1.0f, 1.0f, -1.0f});
  // ratios 1, 1.5, 0.5 -> min(rho A, clip(rho) A) = 1, 1.2, -0.8
  EXPECT_NEAR(clipped_surrogate_loss(logp, old, adv, 0.2).item<double>(), -(1.0 + 1.2 - 0.8) / 3, 1e-6);
}

TEST(PpoLoss, GaeOnAHandWorkedThreeStepExample) {
  auto r = torch::tensor({1.0f, 0.0f, 2.0f}), v = torch::tensor({0.5f, 0.4f, 0.3f});
  auto nv = torch::tensor({0.4f, 0.3f, 0.9f});
  const double g = 0.9, lam = 0.8;  // gamma lambda = 0.72
  // No episode end: delta = (0.86, -0.13, 2.51); A2 = 2.51, A1 = -0.13 + 0.72 * 2.51, A0 = 0.86 + 0.72 A1
  auto a = generalised_advantages(r, v, nv, torch::zeros({3}), torch::zeros({3}), g, lam);
  EXPECT_NEAR(a[2].item<double>(), 2.51, 1e-5);
  EXPECT_NEAR(a[1].item<double>(), 1.6772, 1e-5);
  EXPECT_NEAR(a[0].item<double>(), 2.067584, 1e-5);
  // Terminal at step 1: no bootstrap there (delta1 = -0.4) and nothing flows back across it.
  a = generalised_advantages(r, v, nv, torch::tensor({0.0f, 1.0f, 0.0f}), torch::tensor({0.0f, 1.0f, 0.0f}),
                             g, lam);
  EXPECT_NEAR(a[2].item<double>(), 2.51, 1e-5);
  EXPECT_NEAR(a[1].item<double>(), -0.4, 1e-5);
  EXPECT_NEAR(a[0].item<double>(), 0.86 + 0.72 * -0.4, 1e-5);
  // Truncated at step 1: bootstrapped (delta1 = -0.13) but still nothing flows back.
  a = generalised_advantages(r, v, nv, torch::zeros({3}), torch::tensor({0.0f, 1.0f, 0.0f}), g, lam);
  EXPECT_NEAR(a[1].item<double>(), -0.13, 1e-5);
  EXPECT_NEAR(a[0].item<double>(), 0.86 + 0.72 * -0.13, 1e-5);
}

TEST(GailLoss, RewardIsLogOfDPlusEpsilon) {
  auto r = gail_reward(torch::tensor({0.5f, 0.0f, 1.0f}));
  EXPECT_NEAR(r[0].item<double>(), std::log(0.5 + 1e-8), 1e-6);
  EXPECT_NEAR(r[1].item<double>(), std::log(1e-8), 1e-4);
  EXPECT_NEAR(r[2].item<double>(), 0.0, 1e-6);
}

TEST(GailLoss, TheOtherRewardIsMinusLogOfOneMinusD) {
  auto r = gail_reward(torch::tensor({0.5f, 0.0f, 0.9f, 1.0f}), GailReward::minus_log_one_minus_d);
  EXPECT_NEAR(r[0].item<double>(), -std::log(0.5 + 1e-8), 1e-6);
  EXPECT_NEAR(r[1].item<double>(), 0.0, 1e-6);
  EXPECT_NEAR(r[2].item<double>(), -std::log(0.1 + 1e-8), 1e-5);
  EXPECT_NEAR(r[3].item<double>(), -std::log(1e-8), 1e-4);
  EXPECT_EQ(parse_gail_reward("log_d"), GailReward::log_d);
  EXPECT_THROW(parse_gail_reward("log"), std::runtime_error);
}
