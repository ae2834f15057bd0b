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
#include <random>
#include <iostream>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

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
  std::vector<std::uint8_t> obs(env.spec().obs_bytes());
  const float action[2] = {0.0f, 0.0f};  // 5 m/s, keep lane
  priorlab::ResetOptions options;
  int done_steps = 0, episodes = 0;
  double reset_s = 0;
  env.reset(options, obs.data());
  env.reset_profile();
  auto t0 = std::chrono::steady_clock::now();
  while (done_steps < steps) {
    auto r = env.step(action, obs.data());
    ++done_steps;
    if (r.done()) {
      auto tr = std::chrono::steady_clock::now();
      options.seed++;
      env.reset(options, obs.data());
      reset_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - tr).count();
      ++episodes;
    }
  }
  double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  auto prof = env.profile();
  double step_s = total - reset_s;
  std::printf("%s: %d steps at 5 m/s, %d episodes\n", scenario.c_str(), steps, episodes);
  std::printf("  env steps/s (BEV, excl. resets): %.0f  (episode_step_us %.1f)\n", done_steps / step_s,
              1e6 * step_s / done_steps);
  std::printf("  env steps/s (incl. resets):      %.0f  (mean reset %.1f ms)\n",
              done_steps / total, episodes ? 1e3 * reset_s / episodes : 0.0);
  std::printf("  sumo_step_us %.1f  render_us %.1f  traffic vehicles mean %.1f max %.0f\n",
              prof["sumo_step_us"], prof["render_us"], prof["vehicles_mean"], prof["vehicles_max"]);
  return 0;
}

int render(const std::string& scenario, const std::string& out, const nlohmann::json& config,
           std::uint64_t seed) {
  SumoEnv env(scenario, config);
  std::vector<std::uint8_t> obs(env.spec().obs_bytes());
  priorlab::ResetOptions options;
  options.seed = seed;
  env.reset(options, obs.data());
  const float action[2] = {0.2f, 0.0f};  // 6 m/s, keep lane
  std::vector<std::uint8_t> top(800 * 600 * 3);
  int shots[] = {0, 40, 80, 120, 200, 300};
  int step = 0;
  for (int shot : shots) {
    while (step < shot) {
      auto r = env.step(action, obs.data());
      ++step;
      if (r.done()) {
        std::printf("episode ended at step %d: %s\n", step, priorlab::to_string(r.outcome));
        char name[64];
        std::snprintf(name, sizeof name, "/%s_top_end.png", scenario.c_str());
        env.render_top_view(800, 600, top.data());
        save_rgb(out + name, cv::Mat(600, 800, CV_8UC3, top.data()));
        std::snprintf(name, sizeof name, "/%s_bev_end.png", scenario.c_str());
        save_rgb(out + name, env.last_frame(), 4);
        return 0;
      }
    }
    char name[64];
    std::snprintf(name, sizeof name, "/%s_bev_%03d.png", scenario.c_str(), step);
    save_rgb(out + name, env.last_frame(), 4);
    env.render_top_view(800, 600, top.data());
    std::snprintf(name, sizeof name, "/%s_top_%03d.png", scenario.c_str(), step);
    save_rgb(out + name, cv::Mat(600, 800, CV_8UC3, top.data()));
  }
  return 0;
}

// Episode `repeat` of a flow of a split: episode seed 1000 + flow + 1000 x repeat.
void reset_to_flow(SumoEnv& env, std::vector<std::uint8_t>& obs, bool test, int flow, int repeat = 0) {
  priorlab::ResetOptions options;
  options.split = test ? priorlab::Split::test : priorlab::Split::train;
  options.flow = flow;
  options.seed = 1000 + flow + 1000 * static_cast<std::uint64_t>(repeat);
  env.reset(options, obs.data());
}

int evaluate(const std::string& scenario, const std::string& policy, const nlohmann::json& config,
             const std::string& split, int repeats) {
  SumoEnv env(scenario, config);
  std::vector<std::uint8_t> obs(env.spec().obs_bytes());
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
  std::map<std::string, int> outcomes;
  double success_time = 0, success_time2 = 0, vehicles = 0;
  long vehicle_steps = 0, vehicles_max = 0;
  for (int episode = 0; episode < flows * repeats; ++episode) {
    reset_to_flow(env, obs, test, episode % flows, episode / flows);
    env.reset_profile();
    priorlab::StepResult r;
    int steps = 0;
    while (!r.done()) {
      float action[2] = {static_cast<float>(speed / 5.0 - 1.0), 0.0f};
      if (random || random_speed) action[0] = uniform(rng);
      if (random) action[1] = uniform(rng);
      r = env.step(action, obs.data());
      ++steps;
    }
    auto prof = env.profile();
    vehicles += prof["vehicles_mean"] * steps, vehicle_steps += steps;
    vehicles_max = std::max(vehicles_max, static_cast<long>(prof["vehicles_max"]));
    ++outcomes[priorlab::to_string(r.outcome)];
    if (r.outcome == priorlab::Outcome::success) {
      double t = steps * env.spec().step_seconds;
      success_time += t, success_time2 += t * t;
    }
  }
  int successes = outcomes["success"];
  double mean = successes ? success_time / successes : 0;
  double sd = successes > 1 ? std::sqrt(std::max(0.0, (success_time2 - successes * mean * mean) / (successes - 1))) : 0;
  const int episodes = flows * repeats;
  std::printf("%s %s policy %s, %d episodes: success %d, collision %d, off_road %d, timeout %d; "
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
  std::vector<std::uint8_t> obs(env.spec().obs_bytes());
  const bool test = split == "test";
  const int flows = test ? env.spec().test_flows : env.spec().train_flows;
  int jammed = 0;
  for (int flow = 0; flow < flows; ++flow) {
    reset_to_flow(env, obs, test, flow);
    const float stop[2] = {-1.0f, 0.0f};
    priorlab::StepResult r;
    double count = 0, late_speed = 0;
    int steps = 0, late = 0;
    while (!r.done()) {
      r = env.step(stop, obs.data());
      ++steps;
      count += env.scene().others.size();
      if (steps > env.spec().max_episode_steps - 100) {
        for (const auto& v : env.scene().others) late_speed += v.speed, ++late;
      }
    }
    double mean_speed = late ? late_speed / late : 0;
    jammed += mean_speed < 1.0;
    std::printf("flow %2d: vehicles %.1f, mean speed in the last 10 s %.1f m/s%s\n", flow, count / steps,
                mean_speed, mean_speed < 1.0 ? "  (jammed)" : "");
  }
  std::printf("%s %s: %d of %d flows jammed at the cap\n", scenario.c_str(), split.c_str(), jammed, flows);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    std::string cmd = argc > 1 ? argv[1] : "";
    auto config = [&](int i) {
      return argc > i ? nlohmann::json::parse(argv[i]) : nlohmann::json::object();
    };
    if (cmd == "bench" && argc >= 3)
      return bench(argv[2], argc > 3 ? std::stoi(argv[3]) : 20000, config(4));
    if (cmd == "census" && argc >= 3) return census(argv[2], config(3), argc > 4 ? argv[4] : "test");
    if (cmd == "evaluate" && argc >= 4)
      return evaluate(argv[2], argv[3], config(4), argc > 5 ? argv[5] : "test", argc > 6 ? std::stoi(argv[6]) : 1);
    if (cmd == "render" && argc >= 4)
      return render(argv[2], argv[3], config(4), argc > 5 ? std::stoull(argv[5]) : 3);
    std::cerr << "usage: env_sumo_tool bench SCENARIO [STEPS [CONFIG_JSON]] | "
                 "render SCENARIO OUT_DIR [CONFIG_JSON [SEED]] | "
                 "evaluate SCENARIO POLICY [CONFIG_JSON [SPLIT [REPEATS]]] | census SCENARIO [CONFIG_JSON [SPLIT]]\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << e.what() << "\n";
    return 1;
  }
}
