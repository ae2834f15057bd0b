// env_sumo against real SUMO (libsumo, no mocks): determinism, outcomes, the reference
// population (it never drains, arrivals re-enter, periodic releases), the ego's lane control,
// the bird's-eye view, flows and config errors. Episodes run through the one episode driver
// (priorlab/episode.h) as every caller's do: a test brings the policy, often written from the
// scene, and an observer that looks at each step; single steps after a reset test step() itself.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <vector>

#include <libsumo/libsumo.h>

#include "flows.h"
#include "judge.h"
#include "priorlab/episode.h"
#include "priorlab/geometry.h"
#include "sumo_env.h"

namespace priorlab::env_sumo {
namespace {

using Obs = std::vector<std::uint8_t>;

std::uint64_t fnv(const Obs& data, std::uint64_t h = 1469598103934665603ull) {
  for (auto b : data) h = (h ^ b) * 1099511628211ull;
  return h;
}

struct Trace {
  std::uint64_t obs_hash = 0;
  std::vector<double> ego_x;
  Outcome outcome = Outcome::running;
  int steps = 0;
};

// Calls a function on every step (a test's checks and counts).
struct EachStep : EpisodeObserver {
  std::function<void(const StepView&)> f;
  explicit EachStep(std::function<void(const StepView&)> fn) : f(std::move(fn)) {}
  void on_step(const Environment&, const StepView& step) override { f(step); }
};

// One episode through the driver: `act` writes the action (it may read the scene), `each` sees
// every step, `stop` (asked after each step that did not end it) ends it early.
EpisodeEnd drive(SumoEnv& env, const ResetOptions& options, const std::function<void(float*)>& act,
                 const std::function<void(const StepView&)>& each = nullptr, long max_steps = -1,
                 std::function<bool()> stop = nullptr) {
  EpisodeDriver driver(env);
  FunctionPolicy policy([&](const void*, const Environment&, float* action) {
    act(action);
    return true;
  });
  EachStep observer(each ? each : [](const StepView&) {});
  EpisodeLimits limits;
  limits.max_steps = max_steps;
  limits.stop = std::move(stop);
  return driver.run(policy, options, {&observer}, limits);
}
std::function<void(float*)> constant(float speed, float lane) {
  return [speed, lane](float* a) { a[0] = speed, a[1] = lane; };
}

// A fixed, deterministic action sequence.
Trace run_episode(SumoEnv& env, const ResetOptions& options, int max_steps) {
  struct Tracer : EpisodeObserver {
    SumoEnv& env;
    Trace t;
    explicit Tracer(SumoEnv& e) : env(e) {}
    void on_begin(const Environment& e, const void* obs) override {
      const auto* p = static_cast<const std::uint8_t*>(obs);
      t.obs_hash = fnv(Obs(p, p + e.spec().obs_bytes()));
    }
    void on_step(const Environment& e, const StepView& v) override {
      const auto* p = static_cast<const std::uint8_t*>(v.next_obs);
      t.obs_hash = fnv(Obs(p, p + e.spec().obs_bytes()), t.obs_hash);
      t.ego_x.push_back(env.scene().ego.x);
      for (const auto& o : env.scene().others) t.ego_x.push_back(o.x);
      ++t.steps;
      if (v.result.done()) t.outcome = v.result.outcome;
    }
  } tracer(env);
  EpisodeDriver driver(env);
  int i = 0;
  FunctionPolicy sine([&](const void*, const Environment&, float* action) {
    action[0] = static_cast<float>(std::sin(0.05 * i++)), action[1] = 0.0f;
    return true;
  });
  EpisodeLimits limits;
  limits.max_steps = max_steps;
  driver.run(sine, options, {&tracer}, limits);
  return tracer.t;
}

// The default: the reference's endless heavy traffic.
nlohmann::json busy() { return nlohmann::json::object(); }
nlohmann::json empty_roads() { return {{"traffic_scale", 0.0}}; }

// Pixel (row, col) of channel block k (0 oldest .. 2 newest) of an observation.
cv::Vec3b pixel(const Obs& obs, int row, int col, int k) {
  const std::uint8_t* p = obs.data() + (row * 80 + col) * 9 + 3 * k;
  return {p[0], p[1], p[2]};
}

struct Extent {
  int rmin = 1000, rmax = -1, cmin = 1000, cmax = -1, count = 0;
};
Extent extent_of(const Obs& obs, int k, cv::Vec3b colour) {
  Extent e;
  for (int r = 0; r < 80; ++r)
    for (int c = 0; c < 80; ++c)
      if (pixel(obs, r, c, k) == colour) {
        e.rmin = std::min(e.rmin, r), e.rmax = std::max(e.rmax, r);
        e.cmin = std::min(e.cmin, c), e.cmax = std::max(e.cmax, c);
        ++e.count;
      }
  return e;
}

TEST(EnvSumo, SpecMatchesThePaper) {
  SumoEnv left("left_turn", nlohmann::json::object());
  EXPECT_EQ(left.spec().obs_shape, (std::vector<std::int64_t>{80, 80, 9}));
  EXPECT_EQ(left.spec().obs_dtype, DType::uint8);
  EXPECT_EQ(left.spec().action_dim, 2);
  EXPECT_EQ(left.spec().max_episode_steps, 400);
  EXPECT_DOUBLE_EQ(left.spec().step_seconds, 0.1);
  EXPECT_EQ(left.spec().train_flows, 20);
  EXPECT_EQ(left.spec().test_flows, 50);
  SumoEnv round("roundabout", nlohmann::json::object());
  EXPECT_EQ(round.spec().max_episode_steps, 600);
  // The published schema parses and carries the defaults.
  auto schema = nlohmann::json::parse(config_schema(round.scenario()));
  EXPECT_EQ(schema["properties"]["warmup_s"]["default"], 30.0);
  EXPECT_EQ(schema["properties"]["reward"]["default"], "sparse");
}

TEST(EnvSumo, SameSeedGivesTheSameEpisode) {
  SumoEnv env("left_turn", busy());
  ResetOptions options;
  options.seed = 11;
  Trace a = run_episode(env, options, 120);
  Trace b = run_episode(env, options, 120);
  EXPECT_EQ(a.obs_hash, b.obs_hash);
  EXPECT_EQ(a.ego_x, b.ego_x);
  EXPECT_EQ(a.outcome, b.outcome);
  EXPECT_EQ(a.steps, b.steps);
  // A second environment object in the same process replays it too.
  SumoEnv other("left_turn", busy());
  Trace c = run_episode(other, options, 120);
  EXPECT_EQ(a.obs_hash, c.obs_hash);
}

TEST(EnvSumo, DifferentSeedGivesADifferentEpisode) {
  SumoEnv env("roundabout", busy());
  ResetOptions options;
  options.flow = 3;  // same flow: only SUMO's seed differs
  options.seed = 1;
  Trace a = run_episode(env, options, 60);
  options.seed = 2;
  Trace b = run_episode(env, options, 60);
  EXPECT_NE(a.obs_hash, b.obs_hash);
  EXPECT_NE(a.ego_x, b.ego_x);
}

TEST(EnvSumo, ResetPicksTheRequestedFlow) {
  SumoEnv env("left_turn", nlohmann::json::object());
  Obs obs(env.spec().obs_bytes());
  ResetOptions options;
  options.split = Split::test;
  options.flow = 42;
  env.reset(options, obs.data());
  EXPECT_EQ(env.flow_index(), 42);
  options.flow = 50;
  EXPECT_THROW(env.reset(options, obs.data()), std::runtime_error);
  options.flow = -1;
  options.split = Split::train;
  std::set<int> flows;
  for (std::uint64_t seed = 0; seed < 10; ++seed) {
    options.seed = seed;
    env.reset(options, obs.data());
    EXPECT_LT(env.flow_index(), 20);
    flows.insert(env.flow_index());
  }
  EXPECT_GT(flows.size(), 3u);
}

// The ego waits at its start until an eastbound car approaches, then accelerates straight into
// its path, ignoring right of way.
TEST(EnvSumo, DrivingIntoCrossingTrafficIsACollision) {
  SumoEnv env("left_turn", busy());
  Obs obs(env.spec().obs_bytes());
  int collisions = 0;
  for (std::uint64_t seed = 0; seed < 8 && collisions < 2; ++seed) {
    ResetOptions options;
    options.seed = seed;
    bool go = false;
    auto wait_then_go = [&](float* action) {
      for (const auto& v : env.scene().others) {
        // The ego needs about 3.8 s from standstill to the eastbound lanes (19 m at 2.6 m/s^2);
        // a car at 11-13 m/s covers 42-50 m in that time: go when one is that far from them.
        if (v.road == "WC" && v.x > -50 && v.x < -40 && v.speed > 8) go = true;
      }
      action[0] = go ? 1.0f : -1.0f, action[1] = 0.0f;
    };
    EpisodeEnd end = drive(env, options, wait_then_go, nullptr, 300);
    if (end.result.outcome != Outcome::collision) continue;
    ++collisions;
    EXPECT_TRUE(end.result.terminated);
    EXPECT_FALSE(end.result.truncated);
    EXPECT_DOUBLE_EQ(end.result.reward, -1.0);
    float action[2] = {1.0f, 0.0f};
    EXPECT_THROW(env.step(action, obs.data()), std::runtime_error);  // no step after the end
  }
  EXPECT_GE(collisions, 1);
}

// What the environment publishes for its drivers is its network's: every road it names by role
// is an edge of the network, the ego's path runs along the ego's lanes (their shapes in SUMO),
// and the arc lengths it gives are those of the lanes between the marks.
TEST(EnvSumo, TheDriversMapIsTheNetworks) {
  struct Case {
    const char* scenario;
    std::vector<std::string> lanes;                          // the ego's lanes along its path
    std::vector<std::pair<std::string, std::string>> marks;  // an arc length, the lane ending there
    double tolerance;  // m: the ring is sampled every 2.5 degrees; its junction lanes bulge 0.17 m
  };
  for (const Case& c :
       {Case{
            "left_turn", {"SC_1", ":C_3_0", "CW_0"}, {{"yield_line_s", "SC_1"}, {"merge_s", ":C_3_0"}}, 0.01},
        Case{"roundabout",
             {"E_in_0", ":RE_0_0", "RE_RN_0", ":RN_3_0", "RN_RW_0", ":RW_1_0", "RW_RS_0", ":RS_2_0",
              "S_out_0"},
             {{"yield_line_s", "E_in_0"}, {"merge_s", ":RE_0_0"}, {"ring_exit_s", "RW_RS_0"}},
             0.25}}) {
    SumoEnv env(c.scenario, empty_roads());
    Obs obs(env.spec().obs_bytes());
    env.reset({}, obs.data());
    const Scene& scene = env.scene();
    const std::vector<std::string> edges = libsumo::Edge::getIDList();
    const std::set<std::string> network(edges.begin(), edges.end());
    for (const auto& [key, ids] : scene.names)
      for (const std::string& id : ids)
        EXPECT_TRUE(network.count(id)) << c.scenario << " " << key << ": " << id;
    const geometry::Polyline path = geometry::Polyline::from_flat(scene.lists.at("ego_path"));
    double worst = 0;
    std::map<std::string, double> lane_end;  // arc length at each lane's last point
    for (const std::string& lane : c.lanes) {
      for (const auto& p : libsumo::Lane::getShape(lane).value) {
        double s = 0, d = 0;
        path.project({p.x, p.y}, &s, &d);
        worst = std::max(worst, std::fabs(d));
        lane_end[lane] = s;
      }
    }
    EXPECT_LT(worst, c.tolerance) << c.scenario;
    for (const auto& [fact, lane] : c.marks)
      EXPECT_NEAR(scene.facts.at(fact), lane_end.at(lane), 0.02) << c.scenario << " " << fact;
    if (std::string(c.scenario) == "roundabout") {
      // The ring's radii and lane width are those of its lanes round the published centre.
      const double cx = scene.facts.at("ring_centre_x"), cy = scene.facts.at("ring_centre_y");
      for (const auto& [lane, radius] : std::vector<std::pair<std::string, std::string>>{
               {"RN_RW_0", "ring_outer_radius"}, {"RN_RW_1", "ring_inner_radius"}})
        for (const auto& p : libsumo::Lane::getShape(lane).value)
          EXPECT_NEAR(std::hypot(p.x - cx, p.y - cy), scene.facts.at(radius), 0.05) << lane;
      EXPECT_DOUBLE_EQ(scene.facts.at("lane_width"), libsumo::Lane::getWidth("RN_RW_0"));
    }
  }
}

TEST(EnvSumo, EmptyRoadLeftTurnReachesTheGoal) {
  SumoEnv env("left_turn", empty_roads());
  Obs obs(env.spec().obs_bytes());
  env.reset({}, obs.data());
  EXPECT_TRUE(env.scene().others.empty());
  // The reference's mission: 40 m into the 54.23 m approach; goal 17.5 m of turn and 64 m of CW
  // further on.
  EXPECT_NEAR(env.scene().facts.at("distance_to_conflict"), 14.23, 0.05);
  EXPECT_NEAR(env.scene().facts.at("distance_to_goal"), 14.23 + 17.50 + 64.0, 0.1);
  // The task's part of the scene its drivers read: the route and the ego's limits.
  EXPECT_EQ(env.scene().names.at("ego_route"), (std::vector<std::string>{"SC", "CW"}));
  EXPECT_EQ(env.scene().facts.at("ego_max_accel"), 2.6);
  EXPECT_EQ(env.scene().facts.at("ego_max_decel"), 4.5);
  double max_accel = 0;
  bool valid = true;
  EpisodeEnd end = drive(
      env, {}, constant(1.0f, 0.0f) /* 10 m/s, keep lane */,
      [&](const StepView& v) {
        valid &= v.result.dynamics.valid;
        max_accel = std::max(max_accel, v.result.dynamics.accel);
      },
      400);
  const StepResult& r = end.result;
  const long steps = end.length;
  EXPECT_TRUE(valid);
  EXPECT_EQ(r.outcome, Outcome::success);
  EXPECT_TRUE(r.terminated);
  EXPECT_FALSE(r.truncated);
  EXPECT_DOUBLE_EQ(r.reward, 1.0);
  EXPECT_LE(env.scene().facts.at("distance_to_goal"), 1.0);
  EXPECT_EQ(env.scene().ego.road, "CW");
  EXPECT_LT(steps, 200);              // 96 m at up to 10 m/s
  EXPECT_NEAR(max_accel, 2.6, 0.05);  // the passenger-car limit
  EXPECT_GT(r.dynamics.speed, 9.0);
  auto prof = env.profile();
  EXPECT_GT(prof["sumo_step_us"], 0);
  EXPECT_GT(prof["render_us"], 0);
  env.reset_profile();
  EXPECT_EQ(env.profile()["sumo_step_us"], 0);
}

TEST(EnvSumo, EmptyRoadRoundaboutReachesTheGoalAndShapedRewardPaysSpeed) {
  SumoEnv env("roundabout", nlohmann::json{{"traffic_scale", 0.0}, {"reward", "shaped"}});
  double turned = 0;
  EpisodeEnd end = drive(
      env, {}, constant(1.0f, 0.0f),
      [&](const StepView& v) {
        turned += v.result.dynamics.yaw_rate * 0.1;
        if (!v.result.done()) {
          EXPECT_NEAR(v.result.reward, 0.001 * v.result.dynamics.speed, 1e-12);
        }
      },
      600);
  const StepResult& r = end.result;
  EXPECT_EQ(r.outcome, Outcome::success);
  EXPECT_NEAR(r.reward, 1.0 + 0.001 * r.dynamics.speed, 1e-12);
  EXPECT_EQ(env.scene().ego.road, "S_out");
  // From heading west on the east arm to heading south: a net left turn of 90 degrees
  // (right, left round the ring, right again).
  EXPECT_NEAR(turned, M_PI / 2, 0.3);
}

// On the ring (ten steps after entering RE_RN, at 5 m/s): 30 steps of lane-change commands
// interrupted every third step, then the command held.
TEST(EnvSumo, LaneChangeNeedsTheCommandHeld) {
  SumoEnv env("roundabout", nlohmann::json{{"traffic_scale", 0.0}, {"lane_change_hold_steps", 3}});
  int on_ring = -1;  // steps since the ring was reached, -1 before
  auto command = [&](float* a) {
    if (on_ring < 0 && env.scene().ego.road == "RE_RN") on_ring = 0;
    const int i = on_ring < 0 ? -1 : on_ring++ - 10;  // i: the command's step, < 0 before them
    a[0] = 0.0f;
    a[1] = i < 0 ? 0.0f : (i < 30 ? (i % 3 == 2 ? 0.0f : -1.0f) : -1.0f);
  };
  int held = 0;  // steps of the held command taken while still on the outer lane
  bool interrupted_kept_lane = true;
  drive(
      env, {}, command,
      [&](const StepView&) {
        const int i = on_ring - 11;  // the step just taken
        if (i < 30)
          interrupted_kept_lane &= i < 0 || env.scene().ego.lane_index == 0;
        else if (env.scene().ego.lane_index == 0)
          ++held;
      },
      -1, [&] { return on_ring >= 41 && (env.scene().ego.lane_index == 1 || held >= 40); });
  // Interrupted commands never complete a lane change; held, it does (to the left: the inner lane).
  EXPECT_TRUE(interrupted_kept_lane);
  EXPECT_EQ(env.scene().ego.lane_index, 1);
  EXPECT_GE(held + 1, 3);
}

// Traffic vehicles in the network over an episode in which the ego stands at its start.
struct Census {
  std::vector<std::size_t> counts;  // per step
  long reinserted = 0;
};
Census stand_still(SumoEnv& env, const ResetOptions& options) {
  Census c;
  EpisodeEnd end = drive(env, options, constant(-1.0f, 0.0f),
                         [&](const StepView&) { c.counts.push_back(env.scene().others.size()); });
  EXPECT_EQ(end.result.outcome, Outcome::timeout);
  c.reinserted = env.reinserted();
  return c;
}
double mean_of(const std::vector<std::size_t>& v, std::size_t from, std::size_t to) {
  double sum = 0;
  for (std::size_t i = from; i < to; ++i) sum += static_cast<double>(v[i]);
  return sum / static_cast<double>(to - from);
}

// docs/reference/paper.md, Traffic population: the left turn releases 20 vehicles at t = 0 and
// the roundabout 60 (of which about half fit on its short arms: docs/reference/paper.md, Measured
// traffic); re-insertion keeps them circulating. Without it the left turn's population would
// fall to a few vehicles within the 40 s window (its edges take 5-10 s to drive), so floors of
// 15 and 20 near the start and near the cap fail on any drain. Both floors are the issue's
// targets for the mean.
TEST(EnvSumo, ReferencePopulationDoesNotDrain) {
  for (const std::string name : {"left_turn", "roundabout"}) {
    SumoEnv env(name, busy());
    const double floor = name == "left_turn" ? 15.0 : 20.0;
    for (std::uint64_t seed : {1u, 2u}) {
      ResetOptions options;
      options.split = Split::test;
      options.flow = static_cast<int>(seed) * 7;
      options.seed = seed;
      Census c = stand_still(env, options);
      const std::size_t n = c.counts.size(), window = 50;
      EXPECT_GE(mean_of(c.counts, 0, window), floor) << name << " seed " << seed << " at the start";
      EXPECT_GE(mean_of(c.counts, n - window, n), floor) << name << " seed " << seed << " near the cap";
      // Vehicles did arrive in that time and came back.
      EXPECT_GT(c.reinserted, 5) << name;
    }
  }
  // The light flows, for contrast, hold a few vehicles.
  SumoEnv light("left_turn", nlohmann::json{{"traffic", "bernoulli"}});
  Census c = stand_still(light, {});
  EXPECT_LT(mean_of(c.counts, 0, c.counts.size()), 6.0);
  EXPECT_EQ(c.reinserted, 0);
}

// An arrived vehicle re-enters at the start of its route (position 0 of the first edge) with
// the same id, as SMARTS's endless traffic re-inserts it.
TEST(EnvSumo, ArrivedVehicleReappearsAtItsRouteStart) {
  SumoEnv env("left_turn", busy());
  ResetOptions options;
  options.seed = 4;
  std::map<std::string, std::string> last_road;  // id -> last road seen
  std::set<std::string> gone;                    // seen on a last edge, then missing
  int reappeared = 0;
  drive(
      env, options, constant(-1.0f, 0.0f),
      [&](const StepView&) {
        std::set<std::string> now;
        for (const auto& v : env.scene().others) {
          now.insert(v.id);
          if (gone.count(v.id)) {
            // Back on the first edge of its route (westbound traffic starts on EC, eastbound on
            // WC, the right-turners on SC), near its start.
            const bool first_edge = v.road == "EC" || v.road == "WC" || v.road == "SC";
            EXPECT_TRUE(first_edge) << v.id << " reappeared on " << v.road;
            double from_start = v.road == "EC" ? 60.4 - v.x : (v.road == "WC" ? v.x + 69.0 : v.y + 64.63);
            EXPECT_LT(from_start, 15.0) << v.id;
            gone.erase(v.id);
            ++reappeared;
          }
          last_road[v.id] = v.road;
        }
        for (const auto& [id, road] : last_road) {
          if (!now.count(id) && (road == "CE" || road == "CW")) gone.insert(id);
        }
        for (const auto& id : gone) last_road.erase(id);
      },
      400, [&] { return reappeared >= 3; });
  EXPECT_GE(reappeared, 3);
}

// The route files release every (route, type) again after 144 s: with a longer time limit the
// second release's vehicles (ids ending ".1") enter, and none before it.
TEST(EnvSumo, PeriodicReleasesEnterAfterTheirPeriod) {
  SumoEnv env("left_turn", nlohmann::json{{"time_limit_s", 150.0}});
  ResetOptions options;
  options.seed = 6;
  std::size_t before = 0, after = 0;
  drive(env, options, constant(-1.0f, 0.0f), [&](const StepView&) {
    const double sim_time = env.scene().time + 15.0;
    std::size_t second = 0;
    for (const auto& v : env.scene().others)
      second += v.id.size() > 2 && v.id.compare(v.id.size() - 2, 2, ".1") == 0;
    if (sim_time < 143.9)
      before = std::max(before, second);
    else
      after = std::max(after, second);
  });
  EXPECT_EQ(before, 0u);
  EXPECT_GE(after, 5u);
}

// The ego changes lanes only when told. Moved onto SC's right lane (which only turns right,
// off its route) and left there, it stays, where SUMO's strategic lane changes would have taken
// it back; at the end of that lane the episode ends off_road, at once rather than in a hang.
TEST(EnvSumo, EgoKeepsItsLaneAndADeadEndIsOffRoad) {
  SumoEnv env("left_turn", empty_roads());
  bool changed = false, kept = true;
  long changed_at = -1;
  // 2 m/s with the command to change to the right until it is on the right lane, then 5 m/s
  // keeping the lane.
  auto right_then_keep = [&](float* a) {
    if (!changed && env.scene().ego.lane_index == 0) changed = true;
    a[0] = changed ? 0.0f : -0.6f, a[1] = changed ? 0.0f : 1.0f;
  };
  EpisodeEnd end = drive(
      env, {}, right_then_keep,
      [&](const StepView& v) {
        if (changed && changed_at < 0) changed_at = v.index;
        if (changed && !v.result.done()) kept &= env.scene().ego.lane == "SC_0";
      },
      300);
  const StepResult& r = end.result;
  const long steps = end.length;
  EXPECT_TRUE(changed);
  EXPECT_LE(changed_at, 31);
  EXPECT_TRUE(kept);
  EXPECT_EQ(r.outcome, Outcome::off_road);
  EXPECT_TRUE(r.terminated);
  EXPECT_DOUBLE_EQ(r.reward, -1.0);
  EXPECT_LT(steps, 100);                                                // 14 m at 2-5 m/s, not a timeout
  EXPECT_NEAR(env.scene().facts.at("distance_to_conflict"), 0.0, 1.5);  // at the stop line
}

// In the roundabout both ring lanes lead out (the reference's network), so no exit can be
// missed: an ego that moves to the inner lane and never back leaves from there.
TEST(EnvSumo, RoundaboutExitsFromTheInnerLaneToo) {
  SumoEnv env("roundabout", empty_roads());
  // 8 m/s; on the ring the command to the inner lane until it is there, then straight on.
  bool on_ring = false, inner = false;
  auto to_the_inner_lane = [&](float* a) {
    on_ring |= env.scene().ego.road == "RE_RN";
    inner |= on_ring && env.scene().ego.lane_index == 1;
    a[0] = 0.6f, a[1] = on_ring && !inner ? -1.0f : 0.0f;
  };
  bool inner_to_the_end = true;
  EpisodeEnd end = drive(
      env, {}, to_the_inner_lane,
      [&](const StepView& v) {
        if (!v.result.done() && env.scene().ego.road == "RW_RS")
          inner_to_the_end &= env.scene().ego.lane_index == 1;
      },
      600);
  EXPECT_TRUE(inner);
  EXPECT_TRUE(inner_to_the_end);
  EXPECT_EQ(end.result.outcome, Outcome::success);
}

TEST(EnvSumo, TimeoutIsATruncation) {
  SumoEnv env("left_turn", nlohmann::json{{"traffic_scale", 0.0}, {"time_limit_s", 3.0}});
  EXPECT_EQ(env.spec().max_episode_steps, 30);
  EpisodeEnd end = drive(env, {}, constant(-1.0f, 0.0f));
  const StepResult& r = end.result;
  EXPECT_EQ(end.length, 30);
  EXPECT_TRUE(r.truncated);
  EXPECT_FALSE(r.terminated);
  EXPECT_EQ(r.outcome, Outcome::timeout);
  EXPECT_DOUBLE_EQ(r.reward, 0.0);
  EXPECT_NEAR(env.scene().time, 3.0, 1e-9);
  EXPECT_EQ(env.scene().ego.speed, 0.0);
}

TEST(EnvSumo, BirdsEyeViewIsEgoCentredHeadingUp) {
  SumoEnv env("left_turn", empty_roads());
  Obs obs(env.spec().obs_bytes());
  env.reset({}, obs.data());
  const cv::Vec3b red(210, 30, 30), white(192, 192, 192), road(80, 80, 80);
  // Reset: the two older frames are zeros (docs/reference/paper.md, Observation: the reference's
  // stack starts so).
  for (int k = 0; k < 2; ++k)
    for (int r = 0; r < 80; ++r)
      for (int c = 0; c < 80; ++c) ASSERT_EQ(pixel(obs, r, c, k), cv::Vec3b(0, 0, 0));
  // The ego, SMARTS's 3.68 x 1.47 m box, heading north: 9.2 rows tall, 3.7 columns wide,
  // centred at 39.5.
  Extent ego = extent_of(obs, 2, red);
  EXPECT_NEAR(0.5 * (ego.rmin + ego.rmax), 39.5, 0.6);
  EXPECT_NEAR(0.5 * (ego.cmin + ego.cmax), 39.5, 0.6);
  EXPECT_NEAR(ego.rmax - ego.rmin + 1, 9.2, 1.0);
  EXPECT_NEAR(ego.cmax - ego.cmin + 1, 3.7, 1.0);
  EXPECT_EQ(pixel(obs, 39, 40, 2), red);
  // The road: the ego's lane ahead and behind; the approach's right edge is 4.8 m to the right
  // of the ego's centre (it drives in the left of two 3.2 m lanes): road 0.6 m inside it,
  // nothing 1 m beyond it.
  EXPECT_EQ(pixel(obs, 5, 40, 2), road);
  EXPECT_EQ(pixel(obs, 75, 40, 2), road);
  EXPECT_EQ(pixel(obs, 70, 50, 2), road);
  EXPECT_EQ(pixel(obs, 70, 54, 2), cv::Vec3b(0, 0, 0));

  // A car standing on the right lane 5 m further on: front at 45 m vs the ego's 40 m, so its
  // centre is 5 m ahead (12.5 px up) and 3.2 m to the right (8 px).
  env.add_standing_vehicle("probe", "SC_0", 45.0);
  float stop[2] = {-1.0f, 0.0f};
  env.step(stop, obs.data());
  ASSERT_EQ(env.scene().others.size(), 1u);
  Extent car = extent_of(obs, 2, white);
  EXPECT_NEAR(0.5 * (car.rmin + car.rmax), 39.5 - 12.5, 0.6);
  EXPECT_NEAR(0.5 * (car.cmin + car.cmax), 39.5 + 8.0, 0.6);
  EXPECT_EQ(pixel(obs, 27, 47, 2), white);
  // Oldest first: zeros, then the reset's frame (the ego, no car), then the car.
  EXPECT_EQ(extent_of(obs, 0, red).count, 0);
  EXPECT_EQ(extent_of(obs, 1, white).count, 0);
  EXPECT_EQ(extent_of(obs, 2, red).count, extent_of(obs, 1, red).count);

  // The wide top view draws roads, the car and the ego.
  std::vector<std::uint8_t> top(320 * 240 * 3);
  ASSERT_TRUE(env.render_top_view(320, 240, top.data()));
  int red_px = 0, white_px = 0;
  for (std::size_t i = 0; i < top.size(); i += 3) {
    red_px += top[i] == 210 && top[i + 1] == 30 && top[i + 2] == 30;
    white_px += top[i] == 192 && top[i + 1] == 192 && top[i + 2] == 192;
  }
  EXPECT_GT(red_px, 5);
  EXPECT_GT(white_px, 5);
}

// vehicle_boxes: SMARTS's 3.68 x 1.47 m passenger box for every vehicle (the default, as the
// reference's observations and collisions use it) while SUMO drives its 5 m cars, or SUMO's
// own 5 x 1.8 m.
TEST(EnvSumo, VehicleBoxesAreSmartsOrSumo) {
  for (const std::string mode : {"smarts", "sumo"}) {
    SumoEnv env("left_turn", nlohmann::json{{"traffic_scale", 0.0}, {"vehicle_boxes", mode}});
    Obs obs(env.spec().obs_bytes());
    env.reset({}, obs.data());
    env.add_standing_vehicle("probe", "SC_0", 45.0);
    float stop[2] = {-1.0f, 0.0f};
    env.step(stop, obs.data());
    const double length = mode == "smarts" ? 3.68 : 5.0, width = mode == "smarts" ? 1.47 : 1.8;
    ASSERT_EQ(env.scene().others.size(), 1u);
    EXPECT_DOUBLE_EQ(env.scene().ego.length, length);
    EXPECT_DOUBLE_EQ(env.scene().others[0].length, length) << mode;
    EXPECT_DOUBLE_EQ(env.scene().others[0].width, width) << mode;
    Extent ego = extent_of(obs, 2, cv::Vec3b(210, 30, 30));
    Extent car = extent_of(obs, 2, cv::Vec3b(192, 192, 192));
    EXPECT_NEAR(ego.rmax - ego.rmin + 1, length / 0.4, 1.0) << mode;
    EXPECT_NEAR(car.rmax - car.rmin + 1, length / 0.4, 1.0) << mode;
    EXPECT_NEAR(car.cmax - car.cmin + 1, width / 0.4, 1.0) << mode;
    // Both boxes' fronts are SUMO's front bumpers: 5 m apart, whatever their length.
    EXPECT_NEAR(car.rmin, ego.rmin - 12.5, 1.0) << mode;
  }
}

TEST(EnvSumo, BirdsEyeViewTurnsWithTheEgo) {
  SumoEnv env("roundabout", empty_roads());
  Obs obs;
  drive(
      env, {}, constant(0.0f, 0.0f),
      [&](const StepView& v) {
        const auto* p = static_cast<const std::uint8_t*>(v.next_obs);
        obs.assign(p, p + env.spec().obs_bytes());
      },
      120);
  double heading = env.scene().ego.heading;
  ASSERT_GT(std::abs(std::sin(heading)) * std::abs(std::cos(heading)), 0.1)
      << "the ego should be on the ring, heading diagonally";
  Extent ego = extent_of(obs, 2, cv::Vec3b(210, 30, 30));
  EXPECT_NEAR(0.5 * (ego.rmin + ego.rmax), 39.5, 0.6);
  EXPECT_NEAR(0.5 * (ego.cmin + ego.cmax), 39.5, 0.6);
  EXPECT_NEAR(ego.rmax - ego.rmin + 1, 9.2, 1.0);
  EXPECT_NEAR(ego.cmax - ego.cmin + 1, 3.7, 1.0);
}

std::string read(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The driver types of a route file: its vType lines, without the distribution's weights.
std::string driver_types(const std::string& text) {
  std::string out;
  for (std::size_t p = text.find("<vType "); p != std::string::npos; p = text.find("<vType ", p + 1)) {
    std::string line = text.substr(p, text.find('\n', p) - p);
    auto w = line.find(" probability=\"1\"");
    if (w != std::string::npos) line.erase(w, std::string(" probability=\"1\"").size());
    out += line + "\n";
  }
  return out;
}

TEST(EnvSumo, TrainAndTestFlowsDiffer) {
  for (const std::string name : {"left_turn", "roundabout"}) {
    const Scenario& s = *find_scenario(name);
    std::set<std::string> seen;
    for (int split = 0; split < 2; ++split) {
      for (int i = 0; i < (split ? kTestFlows : kTrainFlows); ++i) {
        std::string text = read(flow_path(default_data_dir(), name, Population::reference, split == 1, i));
        std::string light = read(flow_path(default_data_dir(), name, Population::bernoulli, split == 1, i));
        ASSERT_FALSE(text.empty()) << name << " " << split << " " << i;
        // The shipped files are what the generator makes.
        EXPECT_EQ(text, flow_xml(s, Population::reference, split == 1, i));
        EXPECT_EQ(light, flow_xml(s, Population::bernoulli, split == 1, i));
        // Both populations of a flow have the same drivers; every flow's drivers differ.
        EXPECT_EQ(driver_types(text), driver_types(light));
        seen.insert(driver_types(text));
      }
    }
    EXPECT_EQ(seen.size(), static_cast<std::size_t>(kTrainFlows + kTestFlows)) << name;
    std::string one = flow_xml(s, Population::reference, false, 0);
    std::size_t types = 0, at_zero = 0;
    for (std::size_t p = one.find("<vType "); p != std::string::npos; p = one.find("<vType ", p + 1)) ++types;
    EXPECT_EQ(types, static_cast<std::size_t>(s.driver_types));
    // The reference's release: one vehicle per (route, driver type) at t = 0 (20 and 60) and
    // again every release period: one periodic flow per (route, type) from t = 0.
    char period[64];
    std::snprintf(period, sizeof period, "begin=\"0\" end=\"3600.0000\" period=\"%.4f\"", s.release_period_s);
    for (std::size_t p = one.find(period); p != std::string::npos; p = one.find(period, p + 1)) ++at_zero;
    EXPECT_EQ(at_zero, s.routes.size() * s.driver_types);
    EXPECT_EQ(at_zero, name == "left_turn" ? 20u : 60u);
  }
}

// The roundabout's inner-lane exits wait, at their internal junction, for the outer lane's
// through traffic only, as in the reference's network (networks/reference_junctions.cmake: SUMO
// 1.15's netconvert adds the outer lane's exit as a second foe, which stalls the ring).
TEST(EnvSumo, RoundaboutInnerExitsYieldToTheOuterThroughLaneOnly) {
  std::string net = read(default_data_dir() + "/roundabout.net.xml");
  const std::set<std::string> ring = {"RE_RN", "RN_RW", "RW_RS", "RS_RE"};
  // Internal lanes of ring -> ring connections (the through lanes).
  std::set<std::string> through;
  for (std::size_t p = net.find("<connection from=\""); p != std::string::npos;
       p = net.find("<connection from=\"", p + 1)) {
    std::string line = net.substr(p, net.find('>', p) - p);
    auto attr = [&](const std::string& name) {
      auto a = line.find(" " + name + "=\"");
      if (a == std::string::npos) return std::string();
      a += name.size() + 3;
      return line.substr(a, line.find('"', a) - a);
    };
    if (ring.count(attr("from")) && ring.count(attr("to")) && !attr("via").empty())
      through.insert(attr("via"));
  }
  EXPECT_EQ(through.size(), 8u);  // two lanes at each of four nodes
  int internal = 0;
  for (std::size_t p = net.find("type=\"internal\""); p != std::string::npos;
       p = net.find("type=\"internal\"", p + 1)) {
    std::size_t start = net.rfind('<', p);
    std::string line = net.substr(start, net.find('>', p) - start);
    auto a = line.find("intLanes=\"") + 10;
    std::string foes = line.substr(a, line.find('"', a) - a);
    EXPECT_EQ(foes.find(' '), std::string::npos) << line;
    EXPECT_TRUE(through.count(foes)) << line;
    ++internal;
  }
  EXPECT_EQ(internal, 4);
}

TEST(EnvSumo, BadConfigGetsAClearError) {
  auto message = [](auto&& make) {
    try {
      make();
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message([] { SumoEnv("highway", nlohmann::json::object()); }).find("unknown scenario 'highway'"),
            std::string::npos);
  EXPECT_NE(message([] {
              SumoEnv("left_turn", nlohmann::json{{"data_dir", "/nonexistent"}});
            }).find("missing SUMO network /nonexistent/left_turn.net.xml"),
            std::string::npos);
  EXPECT_NE(message([] {
              SumoEnv("left_turn", nlohmann::json{{"reward", "dense"}});
            }).find("left_turn: reward must be one of [\"sparse\",\"shaped\"], not \"dense\""),
            std::string::npos);
  EXPECT_NE(message([] {
              SumoEnv("left_turn", nlohmann::json{{"traffic_scale", "lots"}});
            }).find("left_turn: traffic_scale must be a number, not \"lots\""),
            std::string::npos);
  EXPECT_EQ(message([] {
              SumoEnv("left_turn", nlohmann::json{{"sed", 1}});
            }),
            "left_turn: sed is not a parameter");
}

}  // namespace
}  // namespace priorlab::env_sumo

// The judge's rules without SUMO (judge.h): the order of the outcomes, the time cap, and the
// paper's sparse and shaped rewards, by hand.
TEST(Judge, OutcomesInTheirOrderAndThePapersRewards) {
  using namespace priorlab;
  using priorlab::env_sumo::judge;
  using priorlab::env_sumo::StepFacts;
  StepFacts f;
  f.max_steps = 400;
  f.steps = 10;
  f.speed = 8.0;
  StepResult r = judge(f);
  EXPECT_EQ(r.outcome, Outcome::running);
  EXPECT_FALSE(r.done());
  EXPECT_EQ(r.reward, 0.0);
  // A collision beats the goal reached on the same step.
  f.collided = true;
  f.at_goal = true;
  r = judge(f);
  EXPECT_EQ(r.outcome, Outcome::collision);
  EXPECT_TRUE(r.terminated);
  EXPECT_FALSE(r.truncated);
  EXPECT_EQ(r.reward, -1.0);
  f.collided = false;
  EXPECT_EQ(judge(f).outcome, Outcome::success);
  EXPECT_EQ(judge(f).reward, 1.0);
  // Gone from the network: the goal at its route's end, off the road elsewhere.
  f.at_goal = false;
  f.ego_present = false;
  f.ego_arrived = true;
  EXPECT_EQ(judge(f).outcome, Outcome::success);
  f.ego_arrived = false;
  EXPECT_EQ(judge(f).outcome, Outcome::off_road);
  EXPECT_EQ(judge(f).reward, -1.0);
  // A missed turn is off the road; the time cap cuts a running episode off, and only that.
  f.ego_present = true;
  f.at_dead_end = true;
  EXPECT_EQ(judge(f).outcome, Outcome::off_road);
  EXPECT_TRUE(judge(f).terminated);
  f.at_dead_end = false;
  f.steps = 400;
  r = judge(f);
  EXPECT_EQ(r.outcome, Outcome::timeout);
  EXPECT_TRUE(r.truncated);
  EXPECT_FALSE(r.terminated);
  EXPECT_EQ(r.reward, 0.0);
  f.at_goal = true;
  EXPECT_EQ(judge(f).outcome, Outcome::success) << "the goal on the last step is a success, not a timeout";
  EXPECT_FALSE(judge(f).truncated);
  // Shaped: 0.001 x speed every step, on top of the sparse reward.
  f.shaped = true;
  EXPECT_DOUBLE_EQ(judge(f).reward, 1.0 + 0.008);
  f.at_goal = false;
  f.steps = 10;
  EXPECT_DOUBLE_EQ(judge(f).reward, 0.008);
}
