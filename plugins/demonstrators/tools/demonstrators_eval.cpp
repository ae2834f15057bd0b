// demonstrators_eval: success rate and duration of a demonstrator over every flow of a split,
// without the host (the host's `priorlab demos evaluate` does the same through plugins).
//   demonstrators_eval ENV DEMONSTRATOR [--split train|test] [--flows N] [--env-config JSON]
//                      [--config JSON] [--seed S] [--trace FLOW] [--json]
//                      [--others | --all-others] [--render DIR [--every N]]
// --trace prints every step of one flow (--others: vehicles within 40 m every second,
// --all-others: all of them); --render DIR writes, for the traced flow (or every flow), the
// agent's BEV (scaled x6) beside the top view every N steps as DIR/flowF_tTTT.png.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "catalog.h"
#include "pendulum.h"
#include "priorlab/episode.h"
#include "priorlab/schema_defaults.h"
#include "sumo_env.h"

using namespace priorlab;

// A tool for people: argument parsing, then one loop over the flows (a line each, or one flow's
// trace and frames) and the summary; kept in one piece so that it reads top to bottom.
int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr,
                 "usage: %s ENV DEMONSTRATOR [--split train|test] [--flows N] [--env-config JSON] [--config "
                 "JSON] [--seed S] [--trace FLOW] [--json]\n",
                 argv[0]);
    return 2;
  }
  std::string env_name = argv[1], demo_name = argv[2], split_name = "train";
  nlohmann::json env_config = nlohmann::json::object(), demo_config = nlohmann::json::object();
  int flows = -1, trace = -2;
  std::uint64_t seed = 0;
  bool as_json = false, show_others = false;
  double others_radius = 40;
  std::string render_dir;
  int render_every = 10;
  for (int i = 3; i < argc; ++i) {
    std::string a = argv[i];
    auto next = [&] { return std::string(i + 1 < argc ? argv[++i] : ""); };
    if (a == "--split")
      split_name = next();
    else if (a == "--flows")
      flows = std::stoi(next());
    else if (a == "--env-config")
      env_config = nlohmann::json::parse(next());
    else if (a == "--config")
      demo_config = nlohmann::json::parse(next());
    else if (a == "--seed")
      seed = std::stoull(next());
    else if (a == "--trace")
      trace = std::stoi(next());
    else if (a == "--json")
      as_json = true;
    else if (a == "--render")
      render_dir = next();
    else if (a == "--every")
      render_every = std::max(1, std::stoi(next()));
    else if (a == "--others")
      show_others = true;
    else if (a == "--all-others")
      show_others = true, others_radius = 1e9;
    else {
      std::fprintf(stderr, "unknown option %s\n", a.c_str());
      return 2;
    }
  }
  std::unique_ptr<Environment> env;
  // The config as the host would hand it over: completed with the schema's defaults.
  if (env_name == "pendulum")
    env = std::make_unique<classic::Pendulum>(
        with_schema_defaults(std::string(classic::Pendulum::schema()), env_config));
  else
    env = std::make_unique<env_sumo::SumoEnv>(env_name, env_config);
  Context context;  // what the host gives a demonstrator: the environment's spec
  context.env_spec = &env->spec();
  auto demo = demonstrators::make_demonstrator(demo_name, demo_config, context);
  const EnvSpec& spec = env->spec();
  Split split = split_name == "test" ? Split::test : Split::train;
  int n = flows > 0 ? flows : (split == Split::test ? spec.test_flows : spec.train_flows);
  if (n <= 0) n = 20;
  const bool flowed = (split == Split::test ? spec.test_flows : spec.train_flows) > 0;
  int successes = 0;
  double sum_d = 0, sum_d2 = 0, sum_return = 0;
  std::vector<std::string> outcomes;
  // Per step of a traced or rendered flow: the trace line and the picture.
  struct Watch : EpisodeObserver {
    int flow = 0, every = 10;
    bool trace = false, others = false;
    double radius = 40;
    std::string render_dir;
    Demonstrator* demo = nullptr;
    void on_step(const Environment& env, const StepView& v) override {
      const auto* sumo = dynamic_cast<const env_sumo::SumoEnv*>(&env);
      if (!render_dir.empty() && sumo && (v.index % every == 0 || v.result.done())) {
        // The agent's BEV (newest frame, 80 x 80, scaled to 480) beside a 640 x 480 top view.
        cv::Mat bev;
        cv::resize(sumo->last_frame(), bev, {480, 480}, 0, 0, cv::INTER_NEAREST);
        std::vector<std::uint8_t> top(640 * 480 * 3);
        sumo->render_top_view(640, 480, top.data());
        cv::Mat both;
        cv::hconcat(bev, cv::Mat(480, 640, CV_8UC3, top.data()), both);
        cv::cvtColor(both, both, cv::COLOR_RGB2BGR);
        char name[64];
        std::snprintf(name, sizeof name, "/flow%d_t%04.1f.png", flow, env.scene().time);
        cv::imwrite(render_dir + name, both);
      }
      if (!trace) return;
      const Scene& s = env.scene();
      std::printf(
          "t=%5.1f a=(%+.2f,%+.2f) v=%5.2f tgt=%4.1f pos=(%6.1f,%6.1f) lane=%s dconf=%6.1f dgoal=%6.1f %s\n",
          s.time, v.action[0], v.action[1], s.ego.speed, s.facts.at("target_speed"), s.ego.x, s.ego.y,
          s.ego.lane.c_str(), s.facts.at("distance_to_conflict"), s.facts.at("distance_to_goal"),
          demonstrators::debug_state(*demo).c_str());
      if (others && (v.index % 10 == 0 || v.result.done()))
        for (const auto& o : s.others)
          if (std::hypot(o.x - s.ego.x, o.y - s.ego.y) < radius)
            std::printf("    %-10s (%6.1f,%6.1f) h=%5.2f v=%5.2f %s\n", o.id.c_str(), o.x, o.y, o.heading,
                        o.speed, o.lane.c_str());
    }
  } watch;
  watch.every = render_every;
  watch.trace = trace >= -1;
  watch.others = show_others;
  watch.radius = others_radius;
  watch.render_dir = render_dir;
  watch.demo = demo.get();
  EpisodeDriver driver(*env);
  DemonstratorPolicy policy(*demo);
  auto t0 = std::chrono::steady_clock::now();
  for (int k = 0; k < n; ++k) {
    int flow = flowed ? k : -1;
    if (trace >= -1 && flowed && trace != k) continue;
    watch.flow = k;
    EpisodeEnd end = driver.run(policy, {seed + static_cast<std::uint64_t>(k), split, flow}, {&watch});
    const StepResult& r = end.result;
    const double ret = end.episode_return;
    const long steps = end.length;
    double duration = steps * (spec.step_seconds > 0 ? spec.step_seconds : 1.0);
    bool ok = r.outcome == Outcome::success;
    sum_return += ret;
    if (ok) {
      ++successes;
      sum_d += duration;
      sum_d2 += duration * duration;
    }
    outcomes.push_back(to_string(r.outcome));
    if (!as_json)
      std::printf("flow %2d: %-9s %5.1f s  return %8.2f\n", k, to_string(r.outcome), duration, ret);
  }
  double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  int episodes = static_cast<int>(outcomes.size());
  double mean = successes ? sum_d / successes : 0;
  double sd =
      successes > 1 ? std::sqrt(std::max(0.0, (sum_d2 - successes * mean * mean) / (successes - 1))) : 0;
  nlohmann::json result = {{"env", env_name},
                           {"demonstrator", demo_name},
                           {"split", split_name},
                           {"env_config", env_config},
                           {"config", demo_config},
                           {"episodes", episodes},
                           {"successes", successes},
                           {"success_rate", episodes ? double(successes) / episodes : 0.0},
                           {"duration_mean_s", mean},
                           {"duration_sd_s", sd},
                           {"mean_return", episodes ? sum_return / episodes : 0.0},
                           {"outcomes", outcomes},
                           {"wall_s", secs}};
  if (as_json)
    std::printf("%s\n", result.dump().c_str());
  else
    std::printf("%s %s %s: success %d/%d, duration %.2f +- %.2f s, mean return %.2f (%.1f s wall)\n",
                env_name.c_str(), demo_name.c_str(), split_name.c_str(), successes, episodes, mean, sd,
                episodes ? sum_return / episodes : 0.0, secs);
  return 0;
}
