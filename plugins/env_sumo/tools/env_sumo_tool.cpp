// env_sumo_tool: a timing loop and PNG frames for people (the host's `priorlab bench env` and
// `priorlab env render` are the supported commands; this works without the host).
//   env_sumo_tool bench SCENARIO [STEPS [CONFIG_JSON]]   steps/s with the BEV at a constant 5 m/s
//   env_sumo_tool render SCENARIO OUT_DIR [CONFIG_JSON [SEED]]   BEV frames, top views as PNG
//   env_sumo_tool census SCENARIO [CONFIG_JSON [SPLIT]]   the traffic alone, the ego standing
//     at its start: per flow the mean count and whether the traffic stands still at the cap.
//   env_sumo_tool evaluate SCENARIO POLICY [CONFIG_JSON [SPLIT [REPEATS]]]   a reference policy on
//     every flow of a split (default test), REPEATS episodes each (default 1, seeds 1000 + flow +
//     1000 x repeat): outcome counts, mean duration of the successes, traffic counts.
//     POLICY: random (both action dimensions uniform), random_speed (target speed uniform in
//     [0, 10] m/s each step, lane kept), or a constant target speed in m/s with the lane kept.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <map>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "priorlab/episode.h"
#include "sumo_env.h"

using priorlab::env_sumo::SumoEnv;

namespace {

void save_rgb(const std::string& path, const cv::Mat& rgb, int scale = 1) {
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  if (scale > 1) cv::resize(bgr, bgr, {}, scale, scale, cv::INTER_NEAREST);
  cv::imwrite(path, bgr);
}

int bench(const std::string& scenario, int steps, const nlohmann::json& config) {
  SumoEnv env(scenario, config);
  priorlab::EpisodeDriver driver(env);
  priorlab::ConstantPolicy cruise({0.0f, 0.0f});  // 5 m/s, keep lane
  // Resets are timed apart: from one episode's end to the next one's first observation.
  priorlab::ResetTimer clock(env);
  int done_steps = 0, episodes = 0;
  while (done_steps < steps) {
    priorlab::EpisodeLimits limits;
    limits.max_steps = steps - done_steps;
    priorlab::ResetOptions options;
    options.seed = static_cast<std::uint64_t>(episodes);
    auto end = driver.run(cruise, options, {&clock}, limits);
    done_steps += static_cast<int>(end.length);
    if (end.done()) ++episodes;
  }
  const double total = clock.elapsed_s();
  auto prof = env.profile();
  double step_s = total - clock.reset_s();
  std::printf("%s: %d steps at 5 m/s, %d episodes\n", scenario.c_str(), steps, episodes);
  std::printf("  env steps/s (BEV, excl. resets): %.0f  (episode_step_us %.1f)\n", done_steps / step_s,
              1e6 * step_s / done_steps);
  std::printf("  env steps/s (incl. resets):      %.0f  (mean reset %.1f ms)\n", done_steps / total,
              clock.resets() ? 1e3 * clock.reset_s() / static_cast<double>(clock.resets()) : 0.0);
  std::printf("  sumo_step_us %.1f  render_us %.1f  traffic vehicles mean %.1f max %.0f\n",
              prof["sumo_step_us"], prof["render_us"], prof["vehicles_mean"], prof["vehicles_max"]);
  return 0;
}

// BEV frames (scaled x4) and top views at fixed steps, and at the episode's end.
int render(const std::string& scenario, const std::string& out, const nlohmann::json& config,
           std::uint64_t seed) {
  SumoEnv env(scenario, config);
  struct Shots : priorlab::EpisodeObserver {
    SumoEnv& env;
    std::string out, scenario;
    std::vector<std::uint8_t> top = std::vector<std::uint8_t>(800 * 600 * 3);
    Shots(SumoEnv& e, std::string o, std::string s) : env(e), out(std::move(o)), scenario(std::move(s)) {}
    void shoot(const std::string& tag) {
      char name[64];
      std::snprintf(name, sizeof name, "/%s_bev_%s.png", scenario.c_str(), tag.c_str());
      save_rgb(out + name, env.last_frame(), 4);
      env.render_top_view(800, 600, top.data());
      std::snprintf(name, sizeof name, "/%s_top_%s.png", scenario.c_str(), tag.c_str());
      save_rgb(out + name, cv::Mat(600, 800, CV_8UC3, top.data()));
    }
    static std::string step_tag(long step) {
      char tag[8];
      std::snprintf(tag, sizeof tag, "%03ld", step);
      return tag;
    }
    void on_begin(const priorlab::Environment&, const void*) override { shoot(step_tag(0)); }
    void on_step(const priorlab::Environment&, const priorlab::StepView& v) override {
      if (v.result.done()) {
        std::printf("episode ended at step %ld: %s\n", v.index, priorlab::to_string(v.result.outcome));
        shoot("end");
      } else if (v.index == 40 || v.index == 80 || v.index == 120 || v.index == 200 || v.index == 300) {
        shoot(step_tag(v.index));
      }
    }
  } shots(env, out, scenario);
  priorlab::EpisodeDriver driver(env);
  priorlab::ConstantPolicy cruise({0.2f, 0.0f});  // 6 m/s, keep lane
  priorlab::ResetOptions options;
  options.seed = seed;
  priorlab::EpisodeLimits limits;
  limits.max_steps = 300;
  driver.run(cruise, options, {&shots}, limits);
  return 0;
}

// Episode `repeat` of a flow of a split: episode seed 1000 + flow + 1000 x repeat.
priorlab::ResetOptions flow_episode(bool test, int flow, int repeat = 0) {
  priorlab::ResetOptions options;
  options.split = test ? priorlab::Split::test : priorlab::Split::train;
  options.flow = flow;
  options.seed = 1000 + flow + 1000 * static_cast<std::uint64_t>(repeat);
  return options;
}

int evaluate(const std::string& scenario, const std::string& policy, const nlohmann::json& config,
             const std::string& split, int repeats) {
  SumoEnv env(scenario, config);
  const bool test = split == "test";
  const int flows = test ? env.spec().test_flows : env.spec().train_flows;
  const bool random = policy == "random", random_speed = policy == "random_speed";
  double speed = 0;
  if (!random && !random_speed) {
    std::size_t used = 0;
    speed = std::stod(policy, &used);
    if (used != policy.size() || speed < 0 || speed > 10)
      throw std::runtime_error("evaluate: POLICY must be random, random_speed or a speed in [0, 10] m/s");
  }
  std::mt19937_64 rng(12345);
  std::uniform_real_distribution<float> uniform(-1.0f, 1.0f);
  priorlab::FunctionPolicy reference([&](const void*, const priorlab::Environment&, float* action) {
    action[0] = static_cast<float>(speed / 5.0 - 1.0);
    action[1] = 0.0f;
    if (random || random_speed) action[0] = uniform(rng);
    if (random) action[1] = uniform(rng);
    return true;
  });
  // The traffic profile is per episode: reset after the ego's reset.
  struct Profile : priorlab::EpisodeObserver {
    SumoEnv& env;
    explicit Profile(SumoEnv& e) : env(e) {}
    void on_begin(const priorlab::Environment&, const void*) override { env.reset_profile(); }
  } profile(env);
  priorlab::EpisodeDriver driver(env);
  std::map<std::string, int> outcomes;
  double success_time = 0, success_time2 = 0, vehicles = 0;
  long vehicle_steps = 0, vehicles_max = 0;
  for (int episode = 0; episode < flows * repeats; ++episode) {
    auto end = driver.run(reference, flow_episode(test, episode % flows, episode / flows), {&profile});
    auto prof = env.profile();
    vehicles += prof["vehicles_mean"] * end.length, vehicle_steps += end.length;
    vehicles_max = std::max(vehicles_max, static_cast<long>(prof["vehicles_max"]));
    ++outcomes[priorlab::to_string(end.result.outcome)];
    if (end.result.outcome == priorlab::Outcome::success) {
      double t = end.length * env.spec().step_seconds;
      success_time += t, success_time2 += t * t;
    }
  }
  int successes = outcomes["success"];
  double mean = successes ? success_time / successes : 0;
  double sd = successes > 1
                  ? std::sqrt(std::max(0.0, (success_time2 - successes * mean * mean) / (successes - 1)))
                  : 0;
  const int episodes = flows * repeats;
  std::printf(
      "%s %s policy %s, %d episodes: success %d, collision %d, off_road %d, timeout %d; "
      "success %.0f%%, duration %.2f +- %.2f s; traffic vehicles mean %.1f max %ld\n",
      scenario.c_str(), split.c_str(), policy.c_str(), episodes, successes, outcomes["collision"],
      outcomes["off_road"], outcomes["timeout"], 100.0 * successes / episodes, mean, sd,
      vehicle_steps ? vehicles / vehicle_steps : 0.0, vehicles_max);
  return 0;
}

// The traffic on its own: the ego stands at its start for the whole episode on every flow of a
// split; per flow the mean traffic count and the mean speed of the traffic in the last 10 s
// (a standing population there is a jam that nothing will clear: SUMO never teleports here).
int census(const std::string& scenario, const nlohmann::json& config, const std::string& split) {
  SumoEnv env(scenario, config);
  const bool test = split == "test";
  const int flows = test ? env.spec().test_flows : env.spec().train_flows;
  struct Count : priorlab::EpisodeObserver {
    long late_after = 0;
    double count = 0, late_speed = 0;
    int late = 0;
    void on_begin(const priorlab::Environment&, const void*) override { count = 0, late_speed = 0, late = 0; }
    void on_step(const priorlab::Environment& env, const priorlab::StepView& v) override {
      count += env.scene().others.size();
      if (v.index > late_after)
        for (const auto& o : env.scene().others) late_speed += o.speed, ++late;
    }
  } counter;
  counter.late_after = env.spec().max_episode_steps - 100;
  priorlab::EpisodeDriver driver(env);
  priorlab::ConstantPolicy stand({-1.0f, 0.0f});
  int jammed = 0;
  for (int flow = 0; flow < flows; ++flow) {
    auto end = driver.run(stand, flow_episode(test, flow), {&counter});
    double mean_speed = counter.late ? counter.late_speed / counter.late : 0;
    jammed += mean_speed < 1.0;
    std::printf("flow %2d: vehicles %.1f, mean speed in the last 10 s %.1f m/s%s\n", flow,
                counter.count / static_cast<double>(end.length), mean_speed,
                mean_speed < 1.0 ? "  (jammed)" : "");
  }
  std::printf("%s %s: %d of %d flows jammed at the cap\n", scenario.c_str(), split.c_str(), jammed, flows);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    std::string cmd = argc > 1 ? argv[1] : "";
    auto config = [&](int i) { return argc > i ? nlohmann::json::parse(argv[i]) : nlohmann::json::object(); };
    if (cmd == "bench" && argc >= 3) return bench(argv[2], argc > 3 ? std::stoi(argv[3]) : 20000, config(4));
    if (cmd == "census" && argc >= 3) return census(argv[2], config(3), argc > 4 ? argv[4] : "test");
    if (cmd == "evaluate" && argc >= 4)
      return evaluate(argv[2], argv[3], config(4), argc > 5 ? argv[5] : "test",
                      argc > 6 ? std::stoi(argv[6]) : 1);
    if (cmd == "render" && argc >= 4)
      return render(argv[2], argv[3], config(4), argc > 5 ? std::stoull(argv[5]) : 3);
    std::cerr << "usage: env_sumo_tool bench SCENARIO [STEPS [CONFIG_JSON]] | "
                 "render SCENARIO OUT_DIR [CONFIG_JSON [SEED]] | "
                 "evaluate SCENARIO POLICY [CONFIG_JSON [SPLIT [REPEATS]]] | census SCENARIO [CONFIG_JSON "
                 "[SPLIT]]\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << e.what() << "\n";
    return 1;
  }
}
