// Plane geometry for driving plugins, on Eigen: points and directions as Eigen::Vector2d, the
// oriented vehicle box with the separating-axis overlap test that env_sumo judges collisions by
// (SMARTS's boxes) and the scripted demonstrators predict conflicts with, and the polyline an
// environment publishes the ego's path as and its drivers measure along. Units: m and rad,
// headings counter-clockwise from +x. Header-only; link priorlab::geometry (it brings Eigen).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

#include <Eigen/Core>

namespace priorlab::geometry {

using Vec2 = Eigen::Vector2d;

// The unit vector of a heading, and the one a quarter turn to its left.
inline Vec2 forward_of(double heading) { return {std::cos(heading), std::sin(heading)}; }
inline Vec2 left_of(double heading) { return {-std::sin(heading), std::cos(heading)}; }

// The z component of the cross product: positive when b lies to the left of a.
inline double cross(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

// A vehicle's box: centre, heading, length along the heading, width across.
struct OrientedBox {
  Vec2 centre = Vec2::Zero();
  double heading = 0, length = 0, width = 0;

  OrientedBox() = default;
  OrientedBox(double x, double y, double heading_, double length_, double width_)
      : centre(x, y), heading(heading_), length(length_), width(width_) {}

  // Front-left, rear-left, rear-right, front-right (counter-clockwise). Each coordinate is
  // (centre + along) + across in that order: the summation order fixes the last bits, and the
  // golden runs' collisions depend on them.
  std::array<Vec2, 4> corners() const {
    const Vec2 along = 0.5 * length * forward_of(heading), across = 0.5 * width * left_of(heading);
    return {
        {centre + along + across, centre - along + across, centre - along - across, centre + along - across}};
  }
};

// Whether two boxes overlap (touching counts): the separating-axis test on the four edge normals,
// after a cheap test of the centres' distance against the half diagonals.
inline bool overlap(const OrientedBox& a, const OrientedBox& b) {
  const Vec2 d = b.centre - a.centre;
  const double reach = 0.5 * std::hypot(a.length, a.width) + 0.5 * std::hypot(b.length, b.width);
  if (d.squaredNorm() > reach * reach) return false;
  const auto ca = a.corners(), cb = b.corners();
  for (double angle : {a.heading, a.heading + M_PI / 2, b.heading, b.heading + M_PI / 2}) {
    const Vec2 axis = forward_of(angle);
    double amin = 1e300, amax = -1e300, bmin = 1e300, bmax = -1e300;
    for (int i = 0; i < 4; ++i) {
      const double pa = ca[i].dot(axis), pb = cb[i].dot(axis);
      amin = std::min(amin, pa), amax = std::max(amax, pa);
      bmin = std::min(bmin, pb), bmax = std::max(bmax, pb);
    }
    if (amax < bmin || bmax < amin) return false;
  }
  return true;
}

// A path as a polyline: arc length s along it, signed lateral offset d (positive to the left).
// An environment and the drivers written for it both measure along the same one, so the
// distances they exchange (a stop line's s) mean the same point to the last bit.
class Polyline {
 public:
  Polyline() = default;
  explicit Polyline(std::vector<Vec2> points) : points_(std::move(points)) {
    s_.assign(points_.size(), 0.0);
    // std::hypot rather than Eigen's norm(): the arc lengths stay those the scripted drivers
    // were tuned on.
    for (std::size_t i = 1; i < points_.size(); ++i) {
      const Vec2 step = points_[i] - points_[i - 1];
      s_[i] = s_[i - 1] + std::hypot(step.x(), step.y());
    }
  }
  // From x0, y0, x1, y1, ... (how Scene::lists carries a path).
  static Polyline from_flat(const std::vector<double>& xy) {
    std::vector<Vec2> points;
    for (std::size_t i = 0; i + 1 < xy.size(); i += 2) points.emplace_back(xy[i], xy[i + 1]);
    return Polyline(std::move(points));
  }
  std::vector<double> flat() const {
    std::vector<double> xy;
    for (const Vec2& p : points_) xy.insert(xy.end(), {p.x(), p.y()});
    return xy;
  }

  double length() const { return s_.empty() ? 0.0 : s_.back(); }
  const std::vector<Vec2>& points() const { return points_; }

  // The point at arc length s (clamped to the ends) and the heading of its segment.
  void at(double s, Vec2* position, double* heading) const {
    if (points_.size() < 2) {
      *position = points_.empty() ? Vec2::Zero() : points_.front();
      *heading = 0;
      return;
    }
    s = std::clamp(s, 0.0, length());
    std::size_t i = std::upper_bound(s_.begin(), s_.end(), s) - s_.begin();
    i = std::clamp<std::size_t>(i, 1, points_.size() - 1);
    const Vec2 &a = points_[i - 1], &b = points_[i];
    const double len = std::max(1e-9, s_[i] - s_[i - 1]);
    const double t = (s - s_[i - 1]) / len;
    const Vec2 u = b - a;
    *position = a + t * u;
    *heading = std::atan2(u.y(), u.x());
  }

  // Projection of a point: arc length of the nearest point and the signed lateral offset. The
  // ends extend straight on, so that points before the start or past the end project too.
  void project(const Vec2& point, double* s_out, double* d_out) const {
    double best = std::numeric_limits<double>::infinity(), best_s = 0, best_d = 0;
    for (std::size_t i = 1; i < points_.size(); ++i) {
      const Vec2 &a = points_[i - 1], &b = points_[i];
      const Vec2 u = b - a, w = point - a;
      const double len2 = u.squaredNorm();
      if (len2 < 1e-12) continue;
      const double t = w.dot(u) / len2;
      const double tc = (i == 1) ? std::min(t, 1.0)
                                 : (i + 1 == points_.size() ? std::max(t, 0.0) : std::clamp(t, 0.0, 1.0));
      const Vec2 off = point - (a + tc * u);
      const double dist = std::hypot(off.x(), off.y());
      if (dist < best) {
        best = dist;
        const double len = std::sqrt(len2);
        best_s = s_[i - 1] + tc * len;
        best_d = cross(u, w) / len;
      }
    }
    *s_out = best_s;
    *d_out = best_d;
  }
  double s_of(const Vec2& point) const {
    double s = 0, d = 0;
    project(point, &s, &d);
    return s;
  }

 private:
  std::vector<Vec2> points_;
  std::vector<double> s_;
};

}  // namespace priorlab::geometry
