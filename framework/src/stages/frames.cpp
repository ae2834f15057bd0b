#include "stages/frames.h"

#include <cstdio>
#include <filesystem>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "core/json_util.h"

namespace priorlab {
namespace fs = std::filesystem;

namespace {
constexpr int kTop = 480;

}  // namespace

bool has_agent_view(const EnvSpec& spec) {
  return spec.obs_dtype == DType::uint8 && spec.obs_shape.size() == 3 && spec.obs_shape[2] % 3 == 0;
}

namespace {
// The newest RGB frame of an HWC uint8 stack (oldest first), or an empty image.
cv::Mat newest_frame(const EnvSpec& spec, const unsigned char* obs) {
  if (!has_agent_view(spec)) return {};
  int h = static_cast<int>(spec.obs_shape[0]), w = static_cast<int>(spec.obs_shape[1]);
  int c = static_cast<int>(spec.obs_shape[2]);
  cv::Mat rgb(h, w, CV_8UC3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int k = 0; k < 3; ++k)
        rgb.at<cv::Vec3b>(y, x)[2 - k] = obs[(y * w + x) * c + (c - 3) + k];  // to BGR
  return rgb;
}
}  // namespace

struct FrameWriter::Impl {
  Impl(FrameOptions options, const EnvSpec& s) : o(std::move(options)), spec(s) {}
  FrameOptions o;
  const EnvSpec& spec;
  std::vector<unsigned char> top_rgb = std::vector<unsigned char>(kTop * kTop * 3);
  cv::VideoWriter video;
  int written = 0;

  void write(const Environment& env, const void* obs_bytes, long step, const StepResult& r) {
    cv::Mat bev = newest_frame(spec, static_cast<const unsigned char*>(obs_bytes));
    bool has_top = env.render_top_view(kTop, kTop, top_rgb.data());
    if (bev.empty() && !has_top) throw UserError("environment '" + o.env_name + "' has no picture to render");
    cv::Mat canvas(kTop + 40, (bev.empty() ? 0 : kTop) + (has_top ? kTop : 0), CV_8UC3,
                   cv::Scalar(30, 30, 30));
    int x = 0;
    if (!bev.empty()) {
      cv::Mat big;
      cv::resize(bev, big, cv::Size(kTop, kTop), 0, 0, cv::INTER_NEAREST);
      big.copyTo(canvas(cv::Rect(0, 0, kTop, kTop)));
      x = kTop;
    }
    if (has_top) {
      cv::Mat rgb(kTop, kTop, CV_8UC3, top_rgb.data()), bgr;
      cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
      bgr.copyTo(canvas(cv::Rect(x, 0, kTop, kTop)));
    }
    const Scene& scene = env.scene();
    char text[200];
    // The commanded target speed where the task's scene publishes one (a driving task's).
    const auto target = scene.facts.find("target_speed");
    char target_text[32] = "";
    if (target != scene.facts.end())
      std::snprintf(target_text, sizeof target_text, "  target %.1f", target->second);
    std::snprintf(text, sizeof text, "t=%.1fs step %ld  speed %.1f m/s%s  %s", scene.time, step,
                  scene.ego.speed, target_text, to_string(r.outcome));
    cv::putText(canvas, text, cv::Point(8, kTop + 27), cv::FONT_HERSHEY_SIMPLEX, 0.6,
                cv::Scalar(230, 230, 230), 1, cv::LINE_AA);
    if (!o.png_dir.empty()) {
      char name[64];
      std::snprintf(name, sizeof name, "frame_%04ld.png", step);
      cv::imwrite((fs::path(o.png_dir) / name).string(), canvas);
    }
    if (!o.video_file.empty()) {
      if (!video.isOpened()) {
        video.open(o.video_file, cv::VideoWriter::fourcc('m', 'p', '4', 'v'),
                   spec.step_seconds > 0 ? 1.0 / (spec.step_seconds * o.every) : 10.0, canvas.size());
        if (!video.isOpened())
          throw UserError(o.video_file + ": cannot write an MP4 (OpenCV has no video backend?)");
      }
      video.write(canvas);
    }
    ++written;
  }
};

FrameWriter::FrameWriter(FrameOptions options, const EnvSpec& spec)
    : impl_(std::make_unique<Impl>(std::move(options), spec)) {}
FrameWriter::~FrameWriter() = default;
void FrameWriter::on_begin(const Environment& env, const void* obs) {
  impl_->write(env, obs, 0, StepResult{});
}
void FrameWriter::on_step(const Environment& env, const StepView& step) {
  if (step.index % impl_->o.every == 0 || step.result.done())
    impl_->write(env, step.next_obs, step.index, step.result);
}
void FrameWriter::on_end(const Environment&, const EpisodeEnd&) {
  if (impl_->video.isOpened()) impl_->video.release();
}
int FrameWriter::written() const { return impl_->written; }

}  // namespace priorlab
