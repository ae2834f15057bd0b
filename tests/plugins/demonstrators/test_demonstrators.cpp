// The demonstrators against real SUMO (libsumo, no mocks) and the pendulum: the keyboard model
// by hand-worked key sequences, determinism, env_sumo's published path and ring as the drivers read them, the
// left-turn styles on the 20 training flows of the reference (heavy) traffic, the roundabout driver's lane
// use, pendulum return, and loading through the host without warnings. The acceptance numbers on
// the 50 test flows are in test_demonstrators_slow.cpp (ctest label "slow").
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <vector>

#include "catalog.h"
#include "demo_eval.h"
#include "geometry.h"
#include "host_fixture.h"
#include "keyboard_demonstrator.h"
#include "keyboard_driver.h"
#include "pendulum.h"
#include "stages/demos.h"
#include "stages/scene_trace.h"
#include "sumo_env.h"

namespace priorlab::demonstrators {
namespace {

// What the host gives a demonstrator: the spec of the environment it drives (its step length).
Context for_env(const Environment& env) {
  Context c;
  c.env_spec = &env.spec();
  return c;
}

std::vector<float> act_and_read(KeyboardDriver& k) {
  std::vector<float> a(2);
  k.action(a.data());
  return a;
}

TEST(KeyboardDriver, SpeedStartsAtTwoStepsByTwoAndClamps) {
  KeyboardDriver k;
  k.reset(0);
  EXPECT_DOUBLE_EQ(k.target_speed(), 2.0);
  EXPECT_FLOAT_EQ(act_and_read(k)[0], -0.6f);  // 2 / 5 - 1
  EXPECT_FLOAT_EQ(act_and_read(k)[1], 0.0f);
  // up x5: 4, 6, 8, 10, 10 (clamped)
  const double ups[] = {4, 6, 8, 10, 10};
  for (double expected : ups) {
    k.observe(0);
    EXPECT_TRUE(k.press(Key::up));
    EXPECT_DOUBLE_EQ(k.target_speed(), expected);
  }
  EXPECT_FLOAT_EQ(act_and_read(k)[0], 1.0f);
  // No key: keeps the last target.
  for (int i = 0; i < 7; ++i) k.observe(0);
  EXPECT_DOUBLE_EQ(k.target_speed(), 10.0);
  // down x6: 8, 6, 4, 2, 0, 0 (clamped)
  const double downs[] = {8, 6, 4, 2, 0, 0};
  for (double expected : downs) {
    k.observe(0);
    k.press(Key::down);
    EXPECT_DOUBLE_EQ(k.target_speed(), expected);
  }
  EXPECT_FLOAT_EQ(act_and_read(k)[0], -1.0f);
  // A new episode starts at 2 m/s again.
  k.reset(1);
  EXPECT_DOUBLE_EQ(k.target_speed(), 2.0);
}

TEST(KeyboardDriver, LaneRequestIsHeldUntilTheLaneIndexChanges) {
  KeyboardDriver k;
  k.reset(0);
  k.observe(0);
  k.press(Key::left);
  // env_sumo: a1 < -1/3 is a change to the left (higher index).
  for (int i = 0; i < 5; ++i) {
    EXPECT_FLOAT_EQ(act_and_read(k)[1], -1.0f);
    k.observe(0);  // still on lane 0: held
  }
  EXPECT_EQ(k.lane_request(), +1);
  k.observe(1);  // the change happened
  EXPECT_EQ(k.lane_request(), 0);
  EXPECT_FLOAT_EQ(act_and_read(k)[1], 0.0f);
  k.press(Key::right);
  EXPECT_FLOAT_EQ(act_and_read(k)[1], 1.0f);
  k.observe(1);
  EXPECT_FLOAT_EQ(act_and_read(k)[1], 1.0f);
  // Pressing the other way replaces the request; releasing ends it.
  k.press(Key::left);
  EXPECT_EQ(k.lane_request(), +1);
  k.release_lane();
  EXPECT_FLOAT_EQ(act_and_read(k)[1], 0.0f);
  // The speed keys do not touch the lane request and vice versa.
  k.press(Key::right);
  k.observe(1);
  k.press(Key::up);
  EXPECT_EQ(k.lane_request(), -1);
  EXPECT_DOUBLE_EQ(k.target_speed(), 4.0);
  k.observe(0);
  EXPECT_EQ(k.lane_request(), 0);
  EXPECT_DOUBLE_EQ(k.target_speed(), 4.0);
}

TEST(KeyboardDriver, HumanPaceRefusesPressesTooCloseTogether) {
  KeyboardDriver::Config c;
  c.min_press_interval_steps = 3;
  KeyboardDriver k(c);
  k.reset(0);
  k.observe(0);
  EXPECT_TRUE(k.press(Key::up));  // step 1: 4
  k.observe(0);
  EXPECT_FALSE(k.press(Key::up));  // step 2: refused
  k.observe(0);
  EXPECT_FALSE(k.press(Key::down));  // step 3: refused
  k.observe(0);
  EXPECT_TRUE(k.press(Key::up));  // step 4: 6
  EXPECT_DOUBLE_EQ(k.target_speed(), 6.0);
  EXPECT_TRUE(k.press(Key::left));  // lane keys are not rate limited
}

TEST(KeyboardDemonstrator, ArrowKeyCodesAndEscape) {
  EXPECT_EQ(key_from_code(65362), Key::up);
  EXPECT_EQ(key_from_code(65364), Key::down);
  EXPECT_EQ(key_from_code(65361), Key::left);
  EXPECT_EQ(key_from_code(65363), Key::right);
  EXPECT_EQ(key_from_code('x'), Key::none);
  EXPECT_TRUE(is_give_up_code(27));
  EXPECT_FALSE(is_give_up_code(65362));
}

TEST(Demonstrators, SameSeedAndFlowGiveTheSameActions) {
  for (const char* name : {"left_turn_aggressive", "left_turn_conservative", "roundabout"}) {
    std::string scenario = std::string(name) == "roundabout" ? "roundabout" : "left_turn";
    env_sumo::SumoEnv env(scenario, nlohmann::json::object());  // the reference traffic
    auto demo = make_demonstrator(name, nlohmann::json::object(), for_env(env));
    Episode a = run(env, *demo, {7, Split::train, 3});
    Episode b = run(env, *demo, {7, Split::train, 3});
    EXPECT_EQ(a.actions, b.actions) << name;
    EXPECT_EQ(a.outcome, b.outcome) << name;
    // Keyboard character: target speeds on the 2 m/s grid, lane values in {-1, 0, 1}.
    for (std::size_t i = 0; i < a.actions.size(); i += 2) {
      double target = (a.actions[i] + 1.0) * 5.0;
      EXPECT_NEAR(target, 2.0 * std::round(target / 2.0), 1e-5) << name;
      EXPECT_TRUE(a.actions[i + 1] == -1.0f || a.actions[i + 1] == 0.0f || a.actions[i + 1] == 1.0f);
    }
  }
}

TEST(Demonstrators, SpeedKeysComeAtMostOneEveryThreeSteps) {
  env_sumo::SumoEnv env("left_turn", nlohmann::json::object());
  auto demo = make_demonstrator("left_turn_conservative", nlohmann::json::object(), for_env(env));
  Episode e = run(env, *demo, {1, Split::train, 5});
  int last_change = -100;
  float previous = -0.6f;  // 2 m/s at the start
  for (std::size_t i = 0; i < e.actions.size(); i += 2) {
    int step = static_cast<int>(i / 2);
    if (e.actions[i] != previous) {
      EXPECT_NEAR(std::fabs(e.actions[i] - previous), 0.4f, 1e-5);  // one 2 m/s press
      EXPECT_GE(step - last_change, 3);
      last_change = step;
      previous = e.actions[i];
    }
  }
}

// The path the scripted drivers follow is the one env_sumo publishes: an ego on empty roads
// stays on it, and the drivers read the ring's roads by role from the scene.
TEST(Demonstrators, PathsFollowTheRoads) {
  struct Case {
    const char* scenario;
    const char* demonstrator;
    nlohmann::json config;  // the roundabout driver keeps to the outer lane, whose path this is
  };
  for (const Case& c : {Case{"left_turn", "left_turn_aggressive", nlohmann::json::object()},
                        Case{"roundabout", "roundabout", {{"use_inner_lane", false}}}}) {
    env_sumo::SumoEnv env(c.scenario, nlohmann::json{{"traffic", "bernoulli"}, {"traffic_scale", 0.0}});
    auto demo = make_demonstrator(c.demonstrator, c.config, for_env(env));
    Episode e = run(env, *demo, {0, Split::train, 0}, /*keep_scenes=*/true);
    const Path path = path_of(e.scenes.front(), "test");
    double worst = 0;
    for (const Scene& scene : e.scenes) {
      double s = 0, d = 0;
      path.project({scene.ego.x, scene.ego.y}, &s, &d);
      worst = std::max(worst, std::fabs(d));
    }
    EXPECT_EQ(e.outcome, Outcome::success) << c.scenario;
    EXPECT_LT(worst, 0.8) << c.scenario;  // junction shapes vs the sampled arc
  }
  env_sumo::SumoEnv env("roundabout", nlohmann::json{{"traffic_scale", 0.0}});
  std::vector<std::uint8_t> obs(env.spec().obs_bytes());
  env.reset({}, obs.data());
  const Ring ring = Ring::of(env.scene(), "test");
  VehicleState v;
  v.road = ":RW_1";  // outer lane through the west junction
  EXPECT_TRUE(ring.on_ring(v));
  EXPECT_FALSE(ring.on_arm(v));
  v.road = ":RW_4";  // the west arm's entry
  EXPECT_FALSE(ring.on_ring(v));
  EXPECT_TRUE(ring.is_entering(v));
  v.road = "RW_RS";
  EXPECT_TRUE(ring.on_ring(v));
  v.road = "S_out";
  EXPECT_TRUE(ring.on_arm(v));
  EXPECT_FALSE(ring.is_entering(v));
  // Unseen road: by position in the annulus.
  v.road = "";
  v.x = 0, v.y = -50.0;
  EXPECT_TRUE(ring.on_ring(v));
  v.y = -40.0;
  EXPECT_FALSE(ring.on_ring(v));
  // A ring vehicle predicted a quarter of its circle on, counter-clockwise round the centre.
  v.x = 52.0, v.y = 0, v.heading = M_PI / 2, v.length = 4, v.width = 2;
  const Box b = predict(v, 0.5 * M_PI * 52.0, &ring);
  EXPECT_NEAR(b.centre.x(), 0.0, 1e-9);
  EXPECT_NEAR(b.centre.y(), 52.0, 1e-9);
  EXPECT_NEAR(b.heading, M_PI, 1e-9);
}

// The reference traffic (about 19 vehicles on the left turn for the whole episode): both styles
// get through, the conservative one stops, waits and is slower (paper: 4-5 s).
TEST(Demonstrators, LeftTurnStylesSucceedOnTheTrainingFlows) {
  expect_left_turn_styles(Split::train, 20, 18);
}

// The styles' decisive moments: the aggressive driver never comes to a stop before the stop
// line and stands (if at all) past it; the conservative one stands still before it.
TEST(Demonstrators, AggressiveNudgesInConservativeStopsBeforeTheLine) {
  env_sumo::SumoEnv env("left_turn", nlohmann::json::object());
  for (const char* name : {"left_turn_aggressive", "left_turn_conservative"}) {
    auto demo = make_demonstrator(name, nlohmann::json::object(), for_env(env));
    int stood_before = 0, stood_past = 0;
    for (int flow = 0; flow < 5; ++flow) {
      Episode t = run(env, *demo, {static_cast<std::uint64_t>(flow), Split::train, flow}, true);
      for (const Scene& s : t.scenes) {
        if (s.ego.speed > 0.1) continue;
        double along = 0, d = 0;
        const double line = s.facts.at("yield_line_s");
        path_of(s, "test").project({s.ego.x, s.ego.y}, &along, &d);
        double front = along + 0.5 * s.ego.length;
        if (front > line - 4.0 && front <= line) ++stood_before;
        if (front > line && front < line + 4.0) ++stood_past;
      }
    }
    if (std::string(name) == "left_turn_aggressive") {
      EXPECT_EQ(stood_before, 0) << name;
    } else {
      EXPECT_GE(stood_before, 5 * 15) << name;  // at least 1.5 s per episode
    }
    (void)stood_past;
  }
}

// On the ring the driver moves to the inner lane and is back on the outer (exit) lane before
// the south exit (the paper's human did). In light traffic the outer lane always has a gap for
// it; in the reference's traffic it often has none, and the driver leaves from the inner lane
// (both lanes exit there): 36 of its 57 exits over the 70 flows were from the outer lane.
TEST(Demonstrators, RoundaboutUsesTheInnerLaneAndLeavesFromTheOuterOne) {
  env_sumo::SumoEnv env("roundabout", nlohmann::json{{"traffic", "bernoulli"}});
  auto demo = make_demonstrator("roundabout", nlohmann::json::object(), for_env(env));
  int inner_episodes = 0, exits = 0, outer_exits = 0;
  for (int flow = 0; flow < 6; ++flow) {
    Episode t = run(env, *demo, {static_cast<std::uint64_t>(flow), Split::train, flow}, true);
    bool inner = false;
    for (std::size_t i = 0; i < t.scenes.size(); ++i) {
      const Scene& s = t.scenes[i];
      inner |= s.ego.road.rfind("R", 0) == 0 && s.ego.lane_index == 1;
      if (s.ego.road == "S_out") {
        ++exits;
        // The last ring lane it was on before the exit.
        for (std::size_t j = i; j-- > 0;)
          if (t.scenes[j].ego.road == "RW_RS") {
            outer_exits += t.scenes[j].ego.lane_index == 0;
            break;
          }
        break;
      }
    }
    inner_episodes += inner;
  }
  EXPECT_GE(inner_episodes, 5);
  EXPECT_GE(exits, 5);
  EXPECT_EQ(outer_exits, exits);
}

TEST(Demonstrators, PendulumSwingUpBeatsMinus250) {
  classic::Pendulum env(nlohmann::json{{"g", 10.0}, {"max_episode_steps", 200}});
  auto demo = make_demonstrator("pendulum_swing_up", nlohmann::json::object(), for_env(env));
  double total = 0;
  for (int seed = 0; seed < 20; ++seed)
    total += run(env, *demo, {static_cast<std::uint64_t>(seed), Split::train, -1}).ret;
  EXPECT_GE(total / 20, -250.0);
}

TEST(Demonstrators, LoadThroughTheHostWithoutWarnings) {
  PluginRegistry registry;
  testkit::load_build_plugins(registry);
  testkit::FailOnWarningLog log;
  Context ctx;
  ctx.log = &log;
  for (const char* name :
       {"left_turn_aggressive", "left_turn_conservative", "roundabout", "keyboard", "pendulum_swing_up"}) {
    const LoadedComponent* c = registry.find(ComponentKind::demonstrator, name);
    ASSERT_NE(c, nullptr) << name;
    EXPECT_EQ(c->library, "demonstrators");
  }
  auto env = registry.create_as<Environment>(ComponentKind::environment, json{{"name", "left_turn"}}, ctx);
  ctx.env_spec = &env->spec();
  auto demo = registry.create_as<Demonstrator>(ComponentKind::demonstrator,
                                               json{{"name", "left_turn_conservative"}, {"gap_s", 3.5}}, ctx);
  EXPECT_EQ(demo->style(), "conservative");
  EXPECT_EQ(run(*env, *demo, {0, Split::train, 0}).outcome, Outcome::success);
  // The keyboard demonstrator is built (the window opens only when an episode begins).
  auto keyboard =
      registry.create_as<Demonstrator>(ComponentKind::demonstrator, json{{"name", "keyboard"}}, ctx);
  EXPECT_EQ(keyboard->style(), "human");
  // Configs are checked against the schemas.
  EXPECT_ANY_THROW(
      registry.create(ComponentKind::demonstrator, json{{"name", "roundabout"}, {"entry_gap_s", -1}}, ctx));
  EXPECT_ANY_THROW(
      registry.create(ComponentKind::demonstrator, json{{"name", "roundabout"}, {"no_such_key", 1}}, ctx));
  auto pendulum =
      registry.create_as<Environment>(ComponentKind::environment, json{{"name", "pendulum"}}, ctx);
  auto swing =
      registry.create_as<Demonstrator>(ComponentKind::demonstrator, json{{"name", "pendulum_swing_up"}}, ctx);
  EXPECT_GE(run(*pendulum, *swing, {3, Split::train, -1}).ret, -400.0);
}

// A scripted driver times its waits and predictions in the environment's steps: without the
// spec it is refused, naming itself, rather than assuming a step length.
TEST(Demonstrators, ScriptedDriversNeedTheEnvironmentsStepLength) {
  try {
    make_demonstrator("roundabout", nlohmann::json::object(), Context{});
    FAIL() << "built without an environment spec";
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find("demonstrator roundabout: needs the environment's spec"),
              std::string::npos)
        << e.what();
  }
}

// The ego's limits the drivers plan with are the environment's, from the scene's task part: a
// scene without them is refused, naming the driver and the fact, rather than assumed.
TEST(Demonstrators, ScriptedDriversPlanWithTheScenesLimits) {
  env_sumo::SumoEnv env("left_turn", nlohmann::json{{"traffic", "bernoulli"}, {"traffic_scale", 0.0}});
  auto demo = make_demonstrator("left_turn_aggressive", nlohmann::json::object(), for_env(env));
  try {
    demo->begin_episode(Scene{});
    FAIL() << "began an episode without the ego's limits";
  } catch (const UserError& e) {
    EXPECT_EQ(
        std::string(e.what()),
        "demonstrator aggressive: the environment's scene has no fact \"ego_max_accel\" (Scene::facts)");
  }
  // Nor is the ego's path assumed: it is the environment's.
  Scene limits_only;
  limits_only.facts = {{"ego_max_accel", 2.6}, {"ego_max_decel", 4.5}};
  try {
    demo->begin_episode(limits_only);
    FAIL() << "began an episode without the ego's path";
  } catch (const UserError& e) {
    EXPECT_EQ(std::string(e.what()),
              "demonstrator aggressive: the environment's scene has no list \"ego_path\" (Scene::lists)");
  }
}

// `demos evaluate --scene-trace` through the host on the roundabout: one row per step of every
// episode, the places along the path in their order, and the leader's figures consistent with
// each other; the demonstrator's episodes as evaluate_demonstrator reports them.
TEST(Demonstrators, SceneTraceHasEveryStepAndTheLeaderAheadOnTheRoundabout) {
  PluginRegistry registry;
  testkit::load_build_plugins(registry);
  testkit::FailOnWarningLog log;
  Context ctx;
  ctx.log = &log;
  auto env = registry.create_as<Environment>(ComponentKind::environment, json{{"name", "roundabout"}}, ctx);
  ctx.env_spec = &env->spec();
  auto demo =
      registry.create_as<Demonstrator>(ComponentKind::demonstrator, json{{"name", "roundabout"}}, ctx);
  const std::string file = (testkit::scratch_dir("trace") / "trace.csv").string();
  json r;
  {
    SceneTrace trace(file);
    r = evaluate_demonstrator(*env, *demo, Split::test, 3, 0, &trace);
  }
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line,
            "episode,flow,step,time_s,s_m,place,speed_mps,target_speed_mps,leader_gap_m,leader_speed_mps,"
            "closing_mps,ttc_s,outcome");
  const std::vector<std::string> order = {"approach", "entry", "ring", "after"};
  std::map<int, long> rows;
  std::map<int, std::string> last_outcome;
  std::map<int, std::size_t> place_index;
  int with_leader = 0;
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
    if (line.back() == ',') f.push_back("");
    ASSERT_EQ(f.size(), 13u) << line;
    const int episode = std::stoi(f[0]);
    EXPECT_EQ(std::stol(f[2]), ++rows[episode]) << line;  // steps count from 1, none missing
    const auto at = std::find(order.begin(), order.end(), f[5]);
    ASSERT_NE(at, order.end()) << line;
    const std::size_t p = static_cast<std::size_t>(at - order.begin());
    EXPECT_GE(p, place_index[episode]) << "places out of order: " << line;
    place_index[episode] = p;
    last_outcome[episode] = f[12];
    if (!f[8].empty()) {
      ++with_leader;
      const double gap = std::stod(f[8]), speed = std::stod(f[6]), lead = std::stod(f[9]),
                   closing = std::stod(f[10]);
      EXPECT_NEAR(closing, speed - lead, 2e-3) << line;
      EXPECT_LE(gap, 80.0) << line;
      if (closing > 0) {  // the CSV's 3 decimals of closing bound the ratio's agreement
        const double ttc = std::max(0.0, gap) / closing;
        EXPECT_NEAR(std::stod(f[11]), ttc, 2e-3 + ttc * 1e-3 / closing) << line;
      }
    }
  }
  ASSERT_EQ(rows.size(), 3u);
  for (int e = 0; e < 3; ++e) {
    const json& ep = r["episodes"][e];
    EXPECT_EQ(last_outcome[e], ep["outcome"].get<std::string>()) << e;
    EXPECT_NEAR(rows[e] * 0.1, ep["duration_s"].get<double>(), 0.11) << e;
    if (ep["outcome"] == "success") {
      EXPECT_EQ(order[place_index[e]], "after") << e;
    }
  }
  EXPECT_GT(with_leader, 0);  // the ring's traffic is ahead of the ego somewhere
}

}  // namespace
}  // namespace priorlab::demonstrators
