#include "render.h"

#include <filesystem>
#include <sstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "priorlab/agent.h"
#include "priorlab/demonstrator.h"
#include "priorlab/episode.h"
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

// Writes the picture every `every` steps (and the first and last) as frame_NNNN.png, and to
// episode.mp4 when asked: the agent's view (the newest frame of its stack, scaled up) beside the
// environment's top view, with a caption.
class FrameWriter : public EpisodeObserver {
 public:
  FrameWriter(const RenderOptions& o, const EnvSpec& spec) : o_(o), spec_(spec), top_rgb_(kTop * kTop * 3) {}
  void on_begin(const Environment& env, const void* obs) override { write(env, obs, 0, StepResult{}); }
  void on_step(const Environment& env, const StepView& step) override {
    if (step.index % o_.every == 0 || step.result.done()) write(env, step.next_obs, step.index, step.result);
  }
  int written() const { return written_; }

 private:
  static constexpr int kTop = 480;
  void write(const Environment& env, const void* obs_bytes, long step, const StepResult& r) {
    const auto* bytes = static_cast<const unsigned char*>(obs_bytes);
    cv::Mat bev = newest_frame(spec_, std::vector<unsigned char>(bytes, bytes + spec_.obs_bytes()));
    bool has_top = env.render_top_view(kTop, kTop, top_rgb_.data());
    if (bev.empty() && !has_top) throw UserError("environment '" + o_.env + "' has no picture to render");
    cv::Mat canvas(kTop + 40, (bev.empty() ? 0 : kTop) + (has_top ? kTop : 0), CV_8UC3, cv::Scalar(30, 30, 30));
    int x = 0;
    if (!bev.empty()) {
      cv::Mat big;
      cv::resize(bev, big, cv::Size(kTop, kTop), 0, 0, cv::INTER_NEAREST);
      big.copyTo(canvas(cv::Rect(0, 0, kTop, kTop)));
      x = kTop;
    }
    if (has_top) {
      cv::Mat rgb(kTop, kTop, CV_8UC3, top_rgb_.data()), bgr;
      cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
      bgr.copyTo(canvas(cv::Rect(x, 0, kTop, kTop)));
    }
    const Scene& scene = env.scene();
    char text[200];
    std::snprintf(text, sizeof text, "t=%.1fs step %ld  speed %.1f m/s  target %.1f  %s", scene.time, step,
                  scene.ego.speed, scene.target_speed, to_string(r.outcome));
    cv::putText(canvas, text, cv::Point(8, kTop + 27), cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(230, 230, 230), 1,
                cv::LINE_AA);
    char name[64];
    std::snprintf(name, sizeof name, "frame_%04ld.png", step);
    cv::imwrite((fs::path(o_.out_dir) / name).string(), canvas);
    if (o_.video) {
      if (!video_.isOpened())
        video_.open((fs::path(o_.out_dir) / "episode.mp4").string(), cv::VideoWriter::fourcc('m', 'p', '4', 'v'),
                    spec_.step_seconds > 0 ? 1.0 / (spec_.step_seconds * o_.every) : 10.0, canvas.size());
      if (video_.isOpened()) video_.write(canvas);
    }
    ++written_;
  }
  const RenderOptions& o_;
  const EnvSpec& spec_;
  std::vector<unsigned char> top_rgb_;
  cv::VideoWriter video_;
  int written_ = 0;
};

}  // namespace

int render_episode(PluginRegistry& registry, const RenderOptions& o) {
  PrintLog log;
  Context ctx;
  ctx.seed = o.seed;
  ctx.log = &log;
  ctx.factory = &registry;
  json env_block = o.env_config;
  env_block["name"] = o.env;
  auto env = registry.create_as<Environment>(ComponentKind::environment, env_block, ctx);
  const EnvSpec& spec = env->spec();
  ctx.env_spec = &spec;

  std::shared_ptr<Demonstrator> demonstrator;
  std::shared_ptr<Agent> agent;
  std::unique_ptr<Policy> policy;
  const std::string& name = o.policy;
  if (name.rfind("demonstrator:", 0) == 0) {
    json block = o.policy_config.empty() ? json::object() : json::parse(o.policy_config);
    block["name"] = name.substr(13);
    demonstrator = registry.create_as<Demonstrator>(ComponentKind::demonstrator, block, ctx);
    policy = std::make_unique<DemonstratorPolicy>(*demonstrator);
  } else if (name.rfind("agent:", 0) == 0) {
    // The run's agent assembled as its train and eval stages assemble it (with its prior and
    // demonstrations), then its last checkpoint's policy.
    fs::path run = name.substr(6);
    fs::path spec_file = run / "stage-train.json";
    if (!fs::exists(spec_file)) throw UserError(run.string() + ": not a run folder (no stage-train.json)");
    agent = assemble_run_agent(registry, read_json_file(spec_file.string()), spec, ctx);
    agent->load((run / "checkpoint" / "agent").string());
    policy = std::make_unique<AgentPolicy>(*agent, ActMode::deterministic);
  } else if (name.rfind("constant:", 0) == 0) {
    std::vector<float> constant;
    std::stringstream parts(name.substr(9));
    std::string part;
    while (std::getline(parts, part, ',')) constant.push_back(std::stof(part));
    if (static_cast<int>(constant.size()) != spec.action_dim)
      throw UserError("--policy constant: needs " + std::to_string(spec.action_dim) + " values");
    policy = std::make_unique<ConstantPolicy>(constant);
  } else if (name == "zero") {
    policy = std::make_unique<ConstantPolicy>(std::vector<float>(spec.action_dim, 0.0f));
  } else if (name == "random") {
    policy = std::make_unique<UniformRandomPolicy>(o.seed, spec.action_dim);
  } else {
    throw UserError("--policy '" + name + "': expected random, zero, constant:..., demonstrator:NAME or agent:RUN_DIR");
  }

  fs::create_directories(o.out_dir);
  FrameWriter frames(o, spec);
  EpisodeDriver driver(*env);
  EpisodeLimits limits;
  limits.max_steps = o.max_steps;
  EpisodeEnd end = driver.run(*policy, {o.seed, o.split == "test" ? Split::test : Split::train, o.flow}, {&frames},
                              limits);
  std::fprintf(stderr, "episode ended: %s after %.1f s\n", to_string(end.result.outcome), env->scene().time);
  env->close();
  return frames.written();
}

}  // namespace priorlab
