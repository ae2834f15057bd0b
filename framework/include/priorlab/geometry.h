// Plane geometry for driving plugins, on Eigen: points and directions as Eigen::Vector2d, and
// the oriented vehicle box with the separating-axis overlap test that env_sumo judges collisions
// by (SMARTS's boxes) and the scripted demonstrators predict conflicts with. Units: m and rad,
// headings counter-clockwise from +x. Header-only; link priorlab::geometry (it brings Eigen).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>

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

}  // namespace priorlab::geometry
