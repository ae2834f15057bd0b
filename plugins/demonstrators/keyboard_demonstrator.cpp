#include "keyboard_demonstrator.h"

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <stdexcept>

#include <opencv2/highgui.hpp>
#include <opencv2/imgproc.hpp>

#include "driving.h"
#include "geometry.h"

namespace priorlab::demonstrators {
namespace {
constexpr const char* kWindow = "priorlab keyboard demonstrator";
}

const Parameters<KeyboardConfig>& KeyboardConfig::parameters() {
  using C = KeyboardConfig;
  static const Parameters<C> table = [] {
    Parameters<C> p("keyboard");
    p.number("slowdown", &C::slowdown, 1.0, Range::above_up_to(0, 20),
             "wall time per step / simulated step time (1: real time)");
    p.integer("window_px", &C::window_px, 480, Range::between(160, 2000),
              "height of each of the two views in the window");
    return p;
  }();
  return table;
}

KeyboardConfig KeyboardConfig::from_json(const nlohmann::json& j) { return parameters().bind(j); }

std::string KeyboardConfig::schema() { return parameters().schema("keyboard").dump(); }

Key key_from_code(int code) {
  switch (code) {
    case 65362:
    case 0x260000:
      return Key::up;  // GTK, Qt/Windows
    case 65364:
    case 0x280000:
      return Key::down;
    case 65361:
    case 0x250000:
      return Key::left;
    case 65363:
    case 0x270000:
      return Key::right;
    default:
      return Key::none;
  }
}

bool is_give_up_code(int code) { return code == 27 || code == 'q' || code == 'Q'; }

KeyboardDemonstrator::KeyboardDemonstrator(const KeyboardConfig& config, const Context& context)
    : config_(config), step_seconds_(step_seconds_of(context, "keyboard")) {
  KeyboardDriver::Config dc;
  dc.min_press_interval_steps = 1;
  driver_ = KeyboardDriver(dc);
  if (context.env_spec) {
    const auto& shape = context.env_spec->obs_shape;
    if (shape.size() == 3 && context.env_spec->obs_dtype == DType::uint8) {
      obs_h_ = static_cast<int>(shape[0]), obs_w_ = static_cast<int>(shape[1]),
      obs_c_ = static_cast<int>(shape[2]);
    } else {
      throw std::runtime_error(
          "keyboard: needs an environment with an RGB bird's-eye observation (H x W x 3k uint8)");
    }
  }
}

KeyboardDemonstrator::~KeyboardDemonstrator() {
  if (window_open_) {
    try {
      cv::destroyWindow(kWindow);
      cv::waitKey(1);
    } catch (...) {
    }
  }
}

void KeyboardDemonstrator::begin_episode(const Scene& scene) {
  if (!window_open_) {
    if (!std::getenv("DISPLAY") && !std::getenv("WAYLAND_DISPLAY"))
      throw std::runtime_error("keyboard: no display (DISPLAY is not set); a person needs a window");
    cv::namedWindow(kWindow, cv::WINDOW_AUTOSIZE);
    window_open_ = true;
  }
  driver_.reset(scene.ego.lane_index);
}

void KeyboardDemonstrator::show(const void* obs, const Scene& scene) {
  const int px = config_.window_px;
  cv::Mat canvas(px + 36, 2 * px, CV_8UC3, cv::Scalar(30, 30, 30));
  // Bird's-eye view: the newest frame is the last 3 channels of each pixel (RGB).
  cv::Mat bev(obs_h_, obs_w_, CV_8UC3);
  const auto* in = static_cast<const std::uint8_t*>(obs);
  for (int r = 0; r < obs_h_; ++r)
    for (int c = 0; c < obs_w_; ++c) {
      const std::uint8_t* p = in + (static_cast<std::size_t>(r) * obs_w_ + c) * obs_c_ + (obs_c_ - 3);
      bev.at<cv::Vec3b>(r, c) = cv::Vec3b(p[2], p[1], p[0]);
    }
  cv::Mat big;
  cv::resize(bev, big, cv::Size(px, px), 0, 0, cv::INTER_NEAREST);
  big.copyTo(canvas(cv::Rect(0, 0, px, px)));
  // Top view round the ego from the scene: 80 m across, north up.
  cv::Mat top = canvas(cv::Rect(px, 0, px, px));
  top.setTo(cv::Scalar(25, 25, 25));
  const double res = 80.0 / px;
  auto to_px = [&](double x, double y) {
    return cv::Point(int(std::lround((x - scene.ego.x) / res + px / 2)),
                     int(std::lround((scene.ego.y - y) / res + px / 2)));
  };
  // The ego's path where the environment publishes one (env_sumo's "ego_path").
  auto path = scene.lists.find("ego_path");
  if (path != scene.lists.end() && path->second.size() >= 4) {
    std::vector<cv::Point> line;
    for (std::size_t i = 0; i + 1 < path->second.size(); i += 2)
      line.push_back(to_px(path->second[i], path->second[i + 1]));
    cv::polylines(top, line, false, cv::Scalar(60, 120, 60), std::max(2, int(3.2 / res)), cv::LINE_AA);
  }
  auto draw = [&](const VehicleState& v, cv::Scalar colour) {
    std::vector<cv::Point> pts;
    for (const Vec2& corner : box_of(v).corners()) pts.push_back(to_px(corner.x(), corner.y()));
    cv::fillConvexPoly(top, pts, colour, cv::LINE_AA);
  };
  for (const auto& v : scene.others) draw(v, cv::Scalar(192, 192, 192));
  draw(scene.ego, cv::Scalar(30, 30, 210));
  const char* lane =
      driver_.lane_request() > 0 ? "  <- lane" : (driver_.lane_request() < 0 ? "  lane ->" : "");
  char text[200];
  std::snprintf(text, sizeof text, "t=%.1fs  speed %.1f m/s  target %.0f m/s%s   arrows: drive, Esc: give up",
                scene.time, scene.ego.speed, driver_.target_speed(), lane);
  cv::putText(canvas, text, cv::Point(8, px + 25), cv::FONT_HERSHEY_SIMPLEX, 0.55, cv::Scalar(230, 230, 230),
              1, cv::LINE_AA);
  cv::imshow(kWindow, canvas);
}

bool KeyboardDemonstrator::act(const void* obs, const Scene& scene, float* action) {
  auto t0 = std::chrono::steady_clock::now();
  driver_.observe(scene.ego.lane_index);
  show(obs, scene);
  const double budget_ms = 1000.0 * step_seconds_ * config_.slowdown;
  // One key per step at most (the driver model), waiting out the rest of the step's wall time.
  bool pressed = false;
  while (true) {
    double used = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    int wait = static_cast<int>(budget_ms - used);
    if (wait < 1) {
      if (!pressed) {
        int code = cv::pollKey();
        if (is_give_up_code(code)) return false;
        driver_.press(key_from_code(code));
      }
      break;
    }
    int code = cv::waitKeyEx(wait);
    if (code < 0) continue;
    if (is_give_up_code(code)) return false;
    if (!pressed) pressed = driver_.press(key_from_code(code)) || key_from_code(code) != Key::none;
  }
  driver_.action(action);
  return true;
}

}  // namespace priorlab::demonstrators
