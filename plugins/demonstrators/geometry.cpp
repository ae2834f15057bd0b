#include "geometry.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace priorlab::demonstrators {
namespace {

std::vector<Vec2> ring_arc(double radius, double from_deg, double to_deg, double step_deg) {
  std::vector<Vec2> out;
  int n = static_cast<int>(std::ceil((to_deg - from_deg) / step_deg));
  for (int i = 0; i <= n; ++i) {
    double a = (from_deg + (to_deg - from_deg) * i / n) * M_PI / 180.0;
    out.emplace_back(radius * std::cos(a), radius * std::sin(a));
  }
  return out;
}

double left_turn_s_of(const Vec2& p) {
  double s = 0, d = 0;
  left_turn_path().project(p, &s, &d);
  return s;
}

double roundabout_s_of(const Vec2& p) {
  double s = 0, d = 0;
  roundabout_path().project(p, &s, &d);
  return s;
}

}  // namespace

Path::Path(std::vector<Vec2> points) : points_(std::move(points)) {
  s_.assign(points_.size(), 0.0);
  // std::hypot rather than Eigen's norm(): the arc lengths stay those the scripted drivers were
  // tuned on, bit for bit.
  for (std::size_t i = 1; i < points_.size(); ++i) {
    const Vec2 step = points_[i] - points_[i - 1];
    s_[i] = s_[i - 1] + std::hypot(step.x(), step.y());
  }
}

Pose Path::at(double s) const {
  if (points_.size() < 2) return {};
  s = std::clamp(s, 0.0, length());
  std::size_t i = std::upper_bound(s_.begin(), s_.end(), s) - s_.begin();
  i = std::clamp<std::size_t>(i, 1, points_.size() - 1);
  const Vec2 &a = points_[i - 1], &b = points_[i];
  double len = std::max(1e-9, s_[i] - s_[i - 1]);
  double t = (s - s_[i - 1]) / len;
  const Vec2 u = b - a;
  return {a + t * u, std::atan2(u.y(), u.x())};
}

void Path::project(const Vec2& point, double* s_out, double* d_out) const {
  double best = std::numeric_limits<double>::infinity(), best_s = 0, best_d = 0;
  for (std::size_t i = 1; i < points_.size(); ++i) {
    const Vec2 &a = points_[i - 1], &b = points_[i];
    const Vec2 u = b - a, w = point - a;
    double len2 = u.squaredNorm();
    if (len2 < 1e-12) continue;
    double t = w.dot(u) / len2;
    // The ends extend straight on, so that points before the start or past the end project too.
    double tc =
        (i == 1) ? std::min(t, 1.0) : (i + 1 == points_.size() ? std::max(t, 0.0) : std::clamp(t, 0.0, 1.0));
    const Vec2 off = point - (a + tc * u);
    double dist = std::hypot(off.x(), off.y());
    if (dist < best) {
      best = dist;
      double len = std::sqrt(len2);
      best_s = s_[i - 1] + tc * len;
      best_d = geometry::cross(u, w) / len;
    }
  }
  *s_out = best_s;
  *d_out = best_d;
}

const Path& left_turn_path() {
  // SC_1, :C_3_0 (the ego's connection to CW lane 0), CW_0.
  static const Path path({{1.60, -64.63},
                          {1.60, -10.40},
                          {1.25, -3.75},
                          {0.20, 1.00},
                          {-1.55, 3.85},
                          {-4.00, 4.80},
                          {-69.00, 4.80}});
  return path;
}

const Path& roundabout_path() {
  static const Path path = [] {
    // E_in_0, then :RE_0_0 (the entry onto ring lane 0).
    std::vector<Vec2> p = {{73.62, 1.60}, {57.29, 1.60}, {55.02, 1.93}, {53.29, 2.93}, {52.12, 4.60}};
    // Ring lane 0 from the entry (51.49, 6.94) at 7.68 degrees to the exit (-6.94, -51.49) at
    // 262.32 degrees, counter-clockwise.
    for (const Vec2& q : ring_arc(kRingOuterRadius, 7.68, 262.32, 2.5)) p.push_back(q);
    // :RS_2_0 (the outer lane's exit), S_out_0.
    for (const Vec2& q : std::vector<Vec2>{
             {-4.60, -52.12}, {-2.93, -53.29}, {-1.93, -55.02}, {-1.60, -57.29}, {-1.60, -71.34}})
      p.push_back(q);
    return Path(std::move(p));
  }();
  return path;
}

const double kLeftTurnMergeEnd = left_turn_s_of({-4.00, 4.80});
const double kRoundaboutRingStart = roundabout_s_of({51.49, 6.94});
const double kRoundaboutExit = roundabout_s_of({-6.94, -51.49});

bool on_ring(const VehicleState& v) {
  const std::string& r = v.road;
  if (r.size() >= 5 && r[0] == 'R' && r[2] == '_' && r[3] == 'R') return true;  // RE_RN ...
  // The ring junctions' through lanes (roundabout.net.xml): outer and inner lane.
  static const char* const through[] = {":RE_3", ":RE_5", ":RN_3", ":RN_5",
                                        ":RS_3", ":RS_5", ":RW_1", ":RW_3"};
  for (const char* t : through)
    if (r == t) return true;
  // Fallback on position: within the ring's annulus.
  double rad = std::hypot(v.x, v.y);
  return r.empty() && rad > kRingInnerRadius - 2.5 && rad < kRingOuterRadius + 2.5;
}

bool is_entering(const VehicleState& v) {
  const std::string& r = v.road;
  if (r.size() > 3 && r.compare(r.size() - 3, 3, "_in") == 0) return true;
  // The ring junctions' entry lanes (onto both ring lanes).
  return r == ":RE_0" || r == ":RN_0" || r == ":RS_0" || r == ":RW_4";
}

Box box_of(const VehicleState& v) { return {v.x, v.y, v.heading, v.length, v.width}; }

Box predict(const VehicleState& v, double distance, bool ring_model) {
  Box b = box_of(v);
  if (ring_model) {
    double r = std::max(1.0, std::hypot(v.x, v.y));
    double a = std::atan2(v.y, v.x) + distance / r;
    b.centre = r * geometry::forward_of(a);
    b.heading = a + M_PI / 2;
  } else {
    b.centre += distance * geometry::forward_of(v.heading);
  }
  return b;
}

}  // namespace priorlab::demonstrators
