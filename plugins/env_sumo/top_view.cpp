// The top view for people (env render, the eval stage's videos): roads, the ego's route and
// goal, every vehicle's box, and the agent's 32 x 32 m field of view, centred on the ego.
#include <algorithm>
#include <cmath>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "bev.h"
#include "sumo_env.h"

namespace priorlab::env_sumo {

bool SumoEnv::render_top_view(int width, int height, std::uint8_t* rgb) const {
  if (!geometry_ready_ || width <= 0 || height <= 0 || !rgb) return false;
  cv::Mat image(height, width, CV_8UC3, rgb);
  image.setTo(cv::Scalar(0, 0, 0));
  const double res = scenario_->top_view_m / width;
  const double x0 = scene_.ego.x - 0.5 * width * res, y0 = scene_.ego.y + 0.5 * height * res;
  draw_roads(roads_, image, x0, y0, res, cv::Scalar(80, 80, 80));
  // The ego's route in green (the paper's Fig. 2 shows the accessible route that way).
  RoadGeometry route;
  const auto& edges = scenario_->ego_route;
  for (const auto& lane : roads_.lanes)
    if (std::find(edges.begin(), edges.end(), lane.edge) != edges.end()) route.lanes.push_back(lane);
  draw_roads(route, image, x0, y0, res, cv::Scalar(50, 110, 50));
  auto to_pixel = [&](const Point2& p) { return Point2((p.x() - x0) / res, (y0 - p.y()) / res); };
  // Goal marker.
  for (const auto& lane : roads_.lanes) {
    if (lane.edge != scenario_->goal_edge || lane.id != scenario_->goal_edge + "_0") continue;
    double left = scenario_->goal_pos;
    for (std::size_t i = 0; i + 1 < lane.shape.size(); ++i) {
      const Point2 segment = lane.shape[i + 1] - lane.shape[i];
      double len = std::hypot(segment.x(), segment.y());
      if (left <= len || i + 2 == lane.shape.size()) {
        double t = std::min(1.0, left / std::max(len, 1e-9));
        Point2 p = to_pixel(lane.shape[i] + t * segment);
        cv::circle(image, cv::Point(int(p.x()), int(p.y())), std::max(3, int(2.0 / res)),
                   cv::Scalar(60, 220, 60), cv::FILLED, cv::LINE_AA);
        break;
      }
      left -= len;
    }
  }
  for (const Box& b : other_boxes_) fill_box(image, b, cv::Scalar(192, 192, 192), to_pixel);
  if (ego_present_ || !done_) fill_box(image, ego_box_, cv::Scalar(210, 30, 30), to_pixel);
  // The agent's 32 x 32 m field of view.
  Box view = ego_box_;
  view.length = view.width = 32.0;
  auto corners = view.corners();
  std::vector<cv::Point> outline;
  for (const auto& c : corners) {
    Point2 p = to_pixel(c);
    outline.emplace_back(int(std::lround(p.x())), int(std::lround(p.y())));
  }
  cv::polylines(image, outline, true, cv::Scalar(230, 200, 40), 1, cv::LINE_AA);
  return true;
}

}  // namespace priorlab::env_sumo
