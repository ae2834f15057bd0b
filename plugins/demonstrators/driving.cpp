#include "driving.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "priorlab/user_error.h"

namespace priorlab::demonstrators {
namespace {

KeyboardDriver::Config driver_config(int key_interval_steps) {
  KeyboardDriver::Config c;
  c.min_press_interval_steps = std::max(1, key_interval_steps);
  return c;
}

}  // namespace

double step_seconds_of(const Context& context, const char* demonstrator) {
  if (!context.env_spec || !(context.env_spec->step_seconds > 0))
    throw UserError(std::string("demonstrator ") + demonstrator +
                    ": needs the environment's spec with its step length (Context::env_spec->step_seconds)");
  return context.env_spec->step_seconds;
}

DrivingDemonstrator::DrivingDemonstrator(int key_interval_steps, double step_seconds)
    : driver_(driver_config(key_interval_steps)), dt_(step_seconds) {}

void DrivingDemonstrator::begin_episode(const Scene& scene) {
  // The ego's limits and its path are the environment's (env_sumo publishes them in the scene).
  max_accel_ = scene.fact("ego_max_accel", reader());
  max_decel_ = scene.fact("ego_max_decel", reader());
  path_ = path_of(scene, reader());
  yield_line_s_ = scene.fact("yield_line_s", reader());
  merge_s_ = scene.fact("merge_s", reader());
  driver_.reset(scene.ego.lane_index);
  last_speed_.clear();
  accel_.clear();
}

void DrivingDemonstrator::observe(const Scene& scene) {
  driver_.observe(scene.ego.lane_index);
  // Accelerations of the others from their speeds a step apart (vehicles come and go).
  std::map<std::string, double> speeds;
  for (const VehicleState& v : scene.others) {
    auto it = last_speed_.find(v.id);
    accel_[v.id] = it == last_speed_.end() ? 0.0 : (v.speed - it->second) / dt_;
    speeds[v.id] = v.speed;
  }
  for (auto it = accel_.begin(); it != accel_.end();)
    it = speeds.count(it->first) ? std::next(it) : accel_.erase(it);
  last_speed_ = std::move(speeds);
}

void DrivingDemonstrator::key_towards(double desired) {
  const double step = driver_.config().speed_step;
  double level =
      std::clamp(std::floor(std::max(0.0, desired) / step + 1e-9) * step, 0.0, driver_.config().max_speed);
  if (level > driver_.target_speed() + 1e-9) {
    driver_.press(Key::up);
  } else if (level < driver_.target_speed() - 1e-9) {
    driver_.press(Key::down);
  }
}

double DrivingDemonstrator::stopping_speed(double distance, double decel) {
  return distance <= 0 ? 0.0 : std::sqrt(2.0 * decel * distance);
}

void DrivingDemonstrator::locate(const Scene& scene, const Path& path, double* s_front, double* d) const {
  double s = 0;
  path.project({scene.ego.x, scene.ego.y}, &s, d);
  *s_front = s + 0.5 * scene.ego.length;
}

double DrivingDemonstrator::follow_speed(
    const Scene& scene, const Path& path, double s_front, double d_ego, double lane_tolerance,
    const std::function<bool(const VehicleState&, double)>& ignore) const {
  double best = std::numeric_limits<double>::infinity();
  for (const VehicleState& v : scene.others) {
    double s = 0, d = 0;
    path.project({v.x, v.y}, &s, &d);
    if (std::fabs(d - d_ego) > lane_tolerance) continue;
    double rear = s - 0.5 * v.length;
    if (s < s_front - 0.5 * scene.ego.length || rear > s_front + 80) continue;
    // Moving roughly along the path (not crossing it).
    double along = std::cos(v.heading - pose_at(path, s).heading);
    if (along < 0.5 && v.speed > 1.0) continue;
    if (ignore && ignore(v, along)) continue;
    double lead_speed = std::max(0.0, v.speed * along);
    double gap = rear - s_front - 4.0;  // keep 4 m standing gap
    double safe = gap <= 0 ? 0.0 : std::sqrt(lead_speed * lead_speed + 2.0 * 3.0 * gap);
    // A time gap of about 1 s at speed as well.
    safe = std::min(safe, lead_speed + std::max(0.0, gap) / 1.0);
    best = std::min(best, safe);
  }
  return best;
}

namespace {

// How far a vehicle drives in t seconds (t < 0: how far back it was): at its speed, or braking
// to a stop at `decel` when it was seen braking, and never through a standing vehicle ahead.
struct Motion {
  const VehicleState* v = nullptr;
  bool ring = false;  // on the check's ring
  double decel = 0;   // m/s^2 >= 0: seen braking
  double cap = 1e9;   // m: a standing vehicle ahead in its lane
  double travel(double t) const {
    if (t <= 0) return v->speed * t;
    double d = v->speed * t;
    if (decel > 0) {
      double stop_t = v->speed / decel;
      d = t < stop_t ? v->speed * t - 0.5 * decel * t * t : 0.5 * v->speed * stop_t;
    }
    return std::min(d, cap);
  }
};

// The vehicles close enough to matter within the check's horizon, each with how it will move.
std::vector<Motion> motions_near(const Scene& scene, const GoCheck& check,
                                 const std::map<std::string, double>& accel) {
  std::vector<Motion> near;
  for (const VehicleState& v : scene.others) {
    double reach = v.speed * (check.horizon_s + check.gap_front_s) + 60.0;
    if (std::hypot(v.x - scene.ego.x, v.y - scene.ego.y) > reach) continue;
    auto seen = accel.find(v.id);
    if (check.ignore && check.ignore(v, seen == accel.end() ? 0.0 : seen->second)) continue;
    Motion m;
    m.v = &v;
    m.ring = check.ring && check.ring->on_ring(v);
    if (check.trust_braking && seen != accel.end() && seen->second < -check.braking_threshold)
      m.decel = -seen->second;
    if (!m.ring) {
      // A vehicle standing ahead in the same lane (straight roads): this one stops behind it.
      for (const VehicleState& w : scene.others) {
        if (&w == &v || w.speed > 0.5) continue;
        double dx = w.x - v.x, dy = w.y - v.y;
        double along = dx * std::cos(v.heading) + dy * std::sin(v.heading);
        double across = -dx * std::sin(v.heading) + dy * std::cos(v.heading);
        if (along > 0 && std::fabs(across) < 1.2)
          m.cap = std::min(m.cap, std::max(0.0, along - 0.5 * (v.length + w.length) - 1.0));
      }
    }
    near.push_back(m);
  }
  return near;
}

// Whether the ego's box at plan time t meets the stretch a vehicle covers from gap_back_s
// before to gap_front_s after t.
bool meets(const Box& ego, const Motion& m, double t, const GoCheck& check) {
  const VehicleState& v = *m.v;
  const double back = m.travel(t - check.gap_back_s), front = m.travel(t + check.gap_front_s);
  if (!m.ring) {
    Box o = predict(v, 0.5 * (back + front), nullptr);
    o.length += (front - back) + 1.0;
    return geometry::overlap(ego, o);
  }
  // Round the ring a straight box would leave the lane: sweep along the arc.
  const Ring& ring = *check.ring;
  const double r = ring.radius_of(v);
  // A vehicle on the inner lane may change out at any moment: it counts on both lanes.
  const bool inner = ring.on_inner_lane(v);
  double step = 2.0;
  for (double dist = back; dist <= front + 1e-9; dist += step) {
    Box o = predict(v, dist, &ring);
    o.length += 1.0;
    if (geometry::overlap(ego, o)) return true;
    const bool now = dist >= m.travel(t - 0.5) && dist <= m.travel(t + 0.5);
    if (inner && check.inner_lane_may_change && now) {
      // The same place on the outer lane: scaled out from the ring's centre.
      double k = ring.outer_radius / std::max(1.0, r);
      o.centre = ring.centre + (o.centre - ring.centre) * k;
      if (geometry::overlap(ego, o)) return true;
    }
    if (front - dist < step && front - dist > 1e-9) step = front - dist;
  }
  return false;
}

}  // namespace

Conflict DrivingDemonstrator::predict_conflict(const Scene& scene, const Path& path, double s_front,
                                               const GoCheck& check) const {
  const double ego_len = scene.ego.length + check.margin_long;
  const double ego_wid = scene.ego.width + check.margin_lat;
  const std::vector<Motion> near = motions_near(scene, check, accel_);
  double s = s_front, speed = scene.ego.speed, target = driver_.target_speed();
  const int interval = driver_.config().min_press_interval_steps;
  int since_press = driver_.can_press_longitudinal() ? interval : 0;
  for (double t = 0; t <= check.horizon_s && s - ego_len < check.s_end; t += dt_) {
    Pose p = pose_at(path, s - 0.5 * scene.ego.length);
    const Box ego_margin{p.position.x(), p.position.y(), p.heading, ego_len, ego_wid};
    const Box ego_exact{p.position.x(), p.position.y(), p.heading, scene.ego.length + 0.2,
                        scene.ego.width + 0.2};
    for (const Motion& m : near) {
      // A standing vehicle (SUMO stops yielding traffic just short of the ego's path) only
      // blocks what it really covers.
      const Box& ego = m.v->speed < 0.5 && m.decel == 0 ? ego_exact : ego_margin;
      if (meets(ego, m, t, check)) return {true, m.v->id, t};
    }
    // The key plan: up once per interval towards the cruise level.
    if (target < check.cruise - 1e-9 && since_press >= interval) {
      target = std::min(check.cruise, target + driver_.config().speed_step);
      since_press = 0;
    }
    ++since_press;
    speed = std::clamp(target, speed - max_decel_ * dt_, speed + max_accel_ * dt_);
    s += speed * dt_;
  }
  return {};
}

}  // namespace priorlab::demonstrators
