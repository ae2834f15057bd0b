#include "bev.h"

#include <cmath>

#include <opencv2/imgproc.hpp>

namespace priorlab::env_sumo {

void draw_roads(const RoadGeometry& roads, cv::Mat& image, double x0, double y0, double res,
                const cv::Scalar& colour) {
  constexpr int kShift = 4;
  auto px = [&](const Point2& p) {
    return cv::Point(static_cast<int>(std::lround((p.x() - x0) / res * (1 << kShift))),
                     static_cast<int>(std::lround((y0 - p.y()) / res * (1 << kShift))));
  };
  for (const auto& junction : roads.junctions) {
    if (junction.size() < 3) continue;
    std::vector<cv::Point> poly;
    for (const auto& p : junction) poly.push_back(px(p));
    cv::fillPoly(image, std::vector<std::vector<cv::Point>>{poly}, colour, cv::LINE_8, kShift);
  }
  // Each lane segment as a filled quad of the lane's width, joints closed with discs.
  for (const auto& lane : roads.lanes) {
    double hw = 0.5 * lane.width;
    for (std::size_t i = 0; i + 1 < lane.shape.size(); ++i) {
      const Point2& a = lane.shape[i];
      const Point2& b = lane.shape[i + 1];
      double len = std::hypot(b.x() - a.x(), b.y() - a.y());
      if (len < 1e-6) continue;
      // The segment's normal scaled to half the lane's width.
      const Point2 n(-(b.y() - a.y()) / len * hw, (b.x() - a.x()) / len * hw);
      cv::Point quad[4] = {px(a + n), px(b + n), px(b - n), px(a - n)};
      cv::fillConvexPoly(image, quad, 4, colour, cv::LINE_8, kShift);
      if (i > 0) {
        cv::circle(image, px(a), static_cast<int>(std::lround(hw / res * (1 << kShift))), colour, cv::FILLED,
                   cv::LINE_8, kShift);
      }
    }
  }
}

void BevRenderer::build(const RoadGeometry& roads) {
  // Margin: the BEV's half diagonal, so a crop never leaves the layer near the network's edge.
  const double margin = kSize * kMetresPerPixel;
  const double res = kLayerMetresPerPixel;
  x0_ = roads.xmin - margin;
  y0_ = roads.ymax + margin;
  int cols = static_cast<int>(std::ceil((roads.xmax - roads.xmin + 2 * margin) / res));
  int rows = static_cast<int>(std::ceil((roads.ymax - roads.ymin + 2 * margin) / res));
  layer_ = cv::Mat(rows, cols, CV_8UC1, cv::Scalar(0));
  draw_roads(roads, layer_, x0_, y0_, res, cv::Scalar(kRoadColour[0]));
}

void BevRenderer::draw(const Box& ego, const std::vector<Box>& others, cv::Mat& frame) const {
  const double res = kMetresPerPixel;
  const double c = std::cos(ego.heading), s = std::sin(ego.heading);
  const double centre = 0.5 * (kSize - 1);  // the ego's centre lies between the middle pixels
  // Frame pixel (u, v) -> world: forward f = (centre - v) res, left l = (centre - u) res,
  // world = ego + f (c, s) + l (-s, c); world -> layer pixel ((x - x0) / lr, (y0 - y) / lr).
  const double k = res / kLayerMetresPerPixel;
  const double du_col = k * s, dv_col = -k * c, du_row = k * c, dv_row = k * s;
  const double col0 = (ego.centre.x() + res * centre * (c - s) - x0_) / kLayerMetresPerPixel;
  const double row0 = (y0_ - ego.centre.y() - res * centre * (s + c)) / kLayerMetresPerPixel;
  const unsigned cols = static_cast<unsigned>(layer_.cols), rows = static_cast<unsigned>(layer_.rows);
  for (int v = 0; v < kSize; ++v) {
    // +0.5: round to the nearest layer pixel (coordinates are positive inside the layer).
    double col = col0 + dv_col * v + 0.5, row = row0 + dv_row * v + 0.5;
    std::uint8_t* out = frame.ptr<std::uint8_t>(v);
    for (int u = 0; u < kSize; ++u, col += du_col, row += du_row, out += 3) {
      int ci = static_cast<int>(col), ri = static_cast<int>(row);
      std::uint8_t g =
          (col >= 0 && row >= 0 && static_cast<unsigned>(ci) < cols && static_cast<unsigned>(ri) < rows)
              ? layer_.ptr<std::uint8_t>(ri)[ci]
              : 0;
      out[0] = out[1] = out[2] = g;
    }
  }
  auto to_pixel = [&](const Point2& p) {
    double dx = p.x() - ego.centre.x(), dy = p.y() - ego.centre.y();
    double f = dx * c + dy * s, l = -dx * s + dy * c;
    return Point2(centre - l / res, centre - f / res);
  };
  const double cull = 0.75 * kSize * res;  // beyond this a vehicle cannot touch the frame
  for (const Box& b : others) {
    if (std::abs(b.centre.x() - ego.centre.x()) > cull || std::abs(b.centre.y() - ego.centre.y()) > cull)
      continue;
    fill_box(frame, b, cv::Scalar(kVehicleColour[0], kVehicleColour[1], kVehicleColour[2]), to_pixel);
  }
  fill_box(frame, ego, cv::Scalar(kEgoColour[0], kEgoColour[1], kEgoColour[2]), to_pixel);
}

}  // namespace priorlab::env_sumo
