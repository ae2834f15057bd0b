#include "render.h"

#include <filesystem>
#include <random>
#include <sstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "priorlab/agent.h"
#include "priorlab/demonstrator.h"
#include "priorlab/environment.h"
#include "stage.h"

namespace priorlab {
namespace fs = std::filesystem;

namespace {

struct PrintLog : Log {
  void write(LogLevel level, const std::string& source, const std::string& message) override {
    if (level >= LogLevel::info) std::fprintf(stderr, "%s: %s\n", source.c_str(), message.c_str());
  }
};

// The newest RGB frame of an HWC uint8 stack (oldest first), or an empty image.
cv::Mat newest_frame(const EnvSpec& spec, const std::vector<unsigned char>& obs) {
  if (spec.obs_dtype != DType::uint8 || spec.obs_shape.size() != 3 || spec.obs_shape[2] % 3 != 0) return {};
  int h = static_cast<int>(spec.obs_shape[0]), w = static_cast<int>(spec.obs_shape[1]);
  int c = static_cast<int>(spec.obs_shape[2]);
  cv::Mat rgb(h, w, CV_8UC3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int k = 0; k < 3; ++k) rgb.at<cv::Vec3b>(y, x)[2 - k] = obs[(y * w + x) * c + (c - 3) + k];  // to BGR
  return rgb;
}

}  // namespace

int render_episode(PluginRegistry& registry, const RenderOptions& o) {
  PrintLog log;
  Context ctx;
  ctx.seed = o.seed;
  ctx.log = &log;
  json env_block = o.env_config;
  env_block["name"] = o.env;
  auto env = registry.create_as<Environment>(ComponentKind::environment, env_block, ctx);
  const EnvSpec& spec = env->spec();
  ctx.env_spec = &spec;

  std::shared_ptr<Demonstrator> demonstrator;
  std::shared_ptr<Agent> agent;
  std::vector<float> constant;
  std::string policy = o.policy;
  if (policy.rfind("demonstrator:", 0) == 0) {
    json block = o.policy_config.empty() ? json::object() : json::parse(o.policy_config);
    block["name"] = policy.substr(13);
    demonstrator = registry.create_as<Demonstrator>(ComponentKind::demonstrator, block, ctx);
  } else if (policy.rfind("agent:", 0) == 0) {
    fs::path run = policy.substr(6);
    json config = read_json_file((run / "config.json").string());
    agent = registry.create_as<Agent>(ComponentKind::agent, config["train"]["agent"], ctx);
    agent->load((run / "checkpoint" / "agent").string());
  } else if (policy.rfind("constant:", 0) == 0) {
    std::stringstream parts(policy.substr(9));
    std::string part;
    while (std::getline(parts, part, ',')) constant.push_back(std::stof(part));
    if (static_cast<int>(constant.size()) != spec.action_dim)
      throw UserError("--policy constant: needs " + std::to_string(spec.action_dim) + " values");
  } else if (policy == "zero") {
    constant.assign(spec.action_dim, 0.0f);
  } else if (policy != "random") {
    throw UserError("--policy '" + policy + "': expected random, zero, constant:..., demonstrator:NAME or agent:RUN_DIR");
  }

  fs::create_directories(o.out_dir);
  std::vector<unsigned char> obs(spec.obs_bytes());
  std::vector<float> action(spec.action_dim);
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<float> uniform(-1.0f, 1.0f);
  env->reset({o.seed, o.split == "test" ? Split::test : Split::train, o.flow}, obs.data());
  if (demonstrator) demonstrator->begin_episode(env->scene());
  const int top = 480;
  std::vector<unsigned char> top_rgb(top * top * 3);
  cv::VideoWriter video;
  int written = 0;
  StepResult r;
  for (int step = 0; step <= o.max_steps; ++step) {
    if (step % o.every == 0 || r.done()) {
      cv::Mat bev = newest_frame(spec, obs);
      bool has_top = env->render_top_view(top, top, top_rgb.data());
      if (bev.empty() && !has_top) throw UserError("environment '" + o.env + "' has no picture to render");
      cv::Mat canvas(top + 40, (bev.empty() ? 0 : top) + (has_top ? top : 0), CV_8UC3, cv::Scalar(30, 30, 30));
      int x = 0;
      if (!bev.empty()) {
        cv::Mat big;
        cv::resize(bev, big, cv::Size(top, top), 0, 0, cv::INTER_NEAREST);
        big.copyTo(canvas(cv::Rect(0, 0, top, top)));
        x = top;
      }
      if (has_top) {
        cv::Mat rgb(top, top, CV_8UC3, top_rgb.data()), bgr;
        cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
        bgr.copyTo(canvas(cv::Rect(x, 0, top, top)));
      }
      const Scene& scene = env->scene();
      char text[200];
      std::snprintf(text, sizeof text, "t=%.1fs step %d  speed %.1f m/s  target %.1f  %s", scene.time, step,
                    scene.ego.speed, scene.target_speed, to_string(r.outcome));
      cv::putText(canvas, text, cv::Point(8, top + 27), cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(230, 230, 230), 1,
                  cv::LINE_AA);
      char name[64];
      std::snprintf(name, sizeof name, "frame_%04d.png", step);
      cv::imwrite((fs::path(o.out_dir) / name).string(), canvas);
      if (o.video) {
        if (!video.isOpened())
          video.open((fs::path(o.out_dir) / "episode.mp4").string(), cv::VideoWriter::fourcc('m', 'p', '4', 'v'),
                     spec.step_seconds > 0 ? 1.0 / (spec.step_seconds * o.every) : 10.0, canvas.size());
        if (video.isOpened()) video.write(canvas);
      }
      ++written;
    }
    if (r.done() || step == o.max_steps) break;
    if (demonstrator) {
      if (!demonstrator->act(obs.data(), env->scene(), action.data())) break;
    } else if (agent) {
      agent->act(obs.data(), ActMode::deterministic, action.data());
    } else if (!constant.empty()) {
      action = constant;
    } else {
      for (auto& a : action) a = uniform(rng);
    }
    r = env->step(action.data(), obs.data());
  }
  std::fprintf(stderr, "episode ended: %s after %.1f s\n", to_string(r.outcome), env->scene().time);
  env->close();
  return written;
}

}  // namespace priorlab
