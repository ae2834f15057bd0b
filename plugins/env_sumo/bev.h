// Bird's-eye-view drawing (paper Sec. III-B, Fig. 3): an ego-centred, heading-up RGB image,
// 80 x 80 px at 0.4 m/px (32 x 32 m), road grey, ego red, other vehicles white, on black.
// The static road layer is drawn once per network, at twice the frame's resolution; each frame
// is an affine (rotated) nearest-neighbour crop of it plus the vehicles as filled rotated
// rectangles, so every pixel has exactly one of the four colours. Nothing is allocated per
// frame.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "priorlab/geometry.h"

namespace priorlab::env_sumo {

// Points and vehicle boxes in the world frame (priorlab/geometry.h: Eigen, the shared box test).
using Point2 = geometry::Vec2;
using Box = geometry::OrientedBox;

struct RoadGeometry {
  struct Lane {
    std::string id, edge;
    std::vector<Point2> shape;
    double width = 3.2;
  };
  std::vector<Lane> lanes;                        // every lane, internal ones included
  std::vector<std::vector<Point2>> junctions;     // junction outlines
  double xmin = 0, ymin = 0, xmax = 0, ymax = 0;  // bounds of all shapes
};

// RGB colours (SMARTS' palette).
inline const cv::Vec3b kRoadColour(80, 80, 80);
inline const cv::Vec3b kEgoColour(210, 30, 30);
inline const cv::Vec3b kVehicleColour(192, 192, 192);

// Draws the road (lanes as thick polylines, junction polygons) into `image`, which maps world
// (x, y) to pixel ((x - x0) / res, (y0 - y) / res). `colour` is RGB.
void draw_roads(const RoadGeometry& roads, cv::Mat& image, double x0, double y0, double res,
                const cv::Scalar& colour);
// Fills a box; `to_pixel` maps world to (fractional) pixel coordinates.
template <class ToPixel>
void fill_box(cv::Mat& image, const Box& box, const cv::Scalar& colour, ToPixel to_pixel);

class BevRenderer {
 public:
  static constexpr int kSize = 80;
  static constexpr double kMetresPerPixel = 0.4;

  void build(const RoadGeometry& roads);
  // Draws one frame around `ego` into `frame` (kSize x kSize, CV_8UC3, RGB).
  void draw(const Box& ego, const std::vector<Box>& others, cv::Mat& frame) const;

 private:
  static constexpr double kLayerMetresPerPixel = 0.5 * kMetresPerPixel;
  // Static road layer, north-up, one channel: the road is grey (R = G = B), so one byte per
  // layer pixel is enough.
  cv::Mat layer_;
  double x0_ = 0, y0_ = 0;
};

}  // namespace priorlab::env_sumo

#include <opencv2/imgproc.hpp>

namespace priorlab::env_sumo {
template <class ToPixel>
void fill_box(cv::Mat& image, const Box& box, const cv::Scalar& colour, ToPixel to_pixel) {
  constexpr int kShift = 4;  // sub-pixel precision: coordinates in 1/16 px
  // OpenCV fills every pixel an edge touches; shrinking by half a pixel makes the fill cover the
  // pixels whose centres lie inside the box.
  Point2 origin = to_pixel(box.centre);
  Point2 ahead =
      to_pixel(Point2(box.centre.x() + std::cos(box.heading), box.centre.y() + std::sin(box.heading)));
  double px_per_m = std::hypot(ahead.x() - origin.x(), ahead.y() - origin.y());
  Box inner = box;
  inner.length = std::max(box.length - 1.0 / px_per_m, 0.5 / px_per_m);
  inner.width = std::max(box.width - 1.0 / px_per_m, 0.5 / px_per_m);
  auto corners = inner.corners();
  cv::Point pts[4];
  for (int i = 0; i < 4; ++i) {
    Point2 p = to_pixel(corners[i]);
    pts[i] = cv::Point(static_cast<int>(std::lround(p.x() * (1 << kShift))),
                       static_cast<int>(std::lround(p.y() * (1 << kShift))));
  }
  cv::fillConvexPoly(image, pts, 4, colour, cv::LINE_8, kShift);
}
}  // namespace priorlab::env_sumo
