// env_sumo_tool: a timing loop and PNG frames for people (the host's `priorlab bench env` and
// `priorlab env render` are the supported commands; this works without the host).
//   env_sumo_tool bench SCENARIO [STEPS [CONFIG_JSON]]   steps/s with the BEV, bare SUMO stepping
//   env_sumo_tool render SCENARIO OUT_DIR [CONFIG_JSON [SEED]]   BEV frames, top views as PNG
#include <chrono>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include <libsumo/libsumo.h>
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
  // Bare SUMO: the same episodes (same seeds, same lengths), libsumo's simulationStep alone,
  // without the ego's commands, the getters or the drawing.
  const int length = episodes ? done_steps / episodes : steps;
  double bare = 0;
  int vehicles = 0, samples = 0;
  options.seed -= episodes;
  for (int done = 0; done < steps; done += length) {
    env.reset(options, obs.data());
    options.seed++;
    auto t1 = std::chrono::steady_clock::now();
    for (int i = 0; i < length; ++i) libsumo::Simulation::step();
    bare += std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
    vehicles += libsumo::Vehicle::getIDCount(), ++samples;
  }
  std::printf("%s: %d steps, %d episodes\n", scenario.c_str(), steps, episodes);
  std::printf("  env steps/s (BEV, excl. resets): %.0f\n", done_steps / step_s);
  std::printf("  env steps/s (incl. resets):      %.0f  (mean reset %.1f ms)\n",
              done_steps / total, episodes ? 1e3 * reset_s / episodes : 0.0);
  std::printf("  sumo_step_us %.1f  render_us %.1f  -> 1e6/sumo_step_us = %.0f\n",
              prof["sumo_step_us"], prof["render_us"], 1e6 / prof["sumo_step_us"]);
  std::printf("  bare libsumo simulationStep: %.0f steps/s (about %.0f vehicles)\n",
              steps / bare, double(vehicles) / samples);
  std::printf("  env vs bare SUMO stepping: %.2fx slower; vs 1e6/sumo_step_us: %.2fx\n",
              (steps / bare) / (done_steps / step_s),
              (1e6 / prof["sumo_step_us"]) / (done_steps / step_s));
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

}  // namespace

int main(int argc, char** argv) {
  try {
    std::string cmd = argc > 1 ? argv[1] : "";
    auto config = [&](int i) {
      return argc > i ? nlohmann::json::parse(argv[i]) : nlohmann::json::object();
    };
    if (cmd == "bench" && argc >= 3)
      return bench(argv[2], argc > 3 ? std::stoi(argv[3]) : 20000, config(4));
    if (cmd == "render" && argc >= 4)
      return render(argv[2], argv[3], config(4), argc > 5 ? std::stoull(argv[5]) : 3);
    std::cerr << "usage: env_sumo_tool bench SCENARIO [STEPS [CONFIG_JSON]] | "
                 "render SCENARIO OUT_DIR [CONFIG_JSON [SEED]]\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << e.what() << "\n";
    return 1;
  }
}
