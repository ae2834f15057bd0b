#include "stages/scene_trace.h"

#include <cerrno>
#include <cmath>
#include <cstring>

#include "priorlab/geometry.h"
#include "priorlab/user_error.h"

namespace priorlab {

namespace {
constexpr const char* kReader = "scene trace";

// The path's heading at arc length s, from the polyline's own interpolation.
double heading_at(const geometry::Polyline& path, double s) {
  geometry::Vec2 p;
  double heading = 0;
  path.at(s, &p, &heading);
  return heading;
}

std::string number(double v) {
  if (!std::isfinite(v)) return "";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f", v);
  return buf;
}

// The leader on a path the ego has been projected onto (s_ego, d_ego): SceneTrace builds the
// path and projects the ego once per step for its own columns and this.
LeaderAhead leader_on(const Scene& scene, const geometry::Polyline& path, double s_ego, double d_ego,
                      double lane_tolerance, double horizon) {
  const double front = s_ego + 0.5 * scene.ego.length;
  LeaderAhead best;
  for (const VehicleState& v : scene.others) {
    double s = 0, d = 0;
    path.project({v.x, v.y}, &s, &d);
    if (std::fabs(d - d_ego) > lane_tolerance || s <= s_ego) continue;
    const double rear = s - 0.5 * v.length, gap = rear - front;
    if (gap > horizon) continue;
    // Along the path, or standing: a vehicle crossing it is a conflict, not a leader.
    const double along = std::cos(v.heading - heading_at(path, s));
    if (along < 0.5 && v.speed > 1.0) continue;
    if (gap < best.gap_m) {
      best.found = true;
      best.id = v.id;
      best.gap_m = gap;
      best.speed_mps = std::max(0.0, v.speed * along);
    }
  }
  if (best.found) best.closing_mps = scene.ego.speed - best.speed_mps;
  return best;
}
}  // namespace

LeaderAhead leader_ahead(const Scene& scene, double lane_tolerance, double horizon) {
  const geometry::Polyline path = geometry::Polyline::from_flat(scene.list("ego_path", kReader));
  double s_ego = 0, d_ego = 0;
  path.project({scene.ego.x, scene.ego.y}, &s_ego, &d_ego);
  return leader_on(scene, path, s_ego, d_ego, lane_tolerance, horizon);
}

std::string place_on_path(const Scene& scene, double s) {
  auto fact = [&](const char* key) {
    auto it = scene.facts.find(key);
    return it == scene.facts.end() ? std::numeric_limits<double>::quiet_NaN() : it->second;
  };
  const double yield = fact("yield_line_s"), merge = fact("merge_s"), exit = fact("ring_exit_s");
  if (std::isnan(yield) && std::isnan(merge)) return "";
  if (!std::isnan(yield) && s < yield) return "approach";
  if (!std::isnan(merge) && s < merge) return "entry";
  if (!std::isnan(exit) && s < exit) return "ring";
  return "after";
}

SceneTrace::SceneTrace(const std::string& file) : file_(file) {
  out_ = std::fopen(file.c_str(), "w");
  if (!out_) throw UserError(file + ": cannot be written (" + std::strerror(errno) + ")");
  std::fprintf(out_,
               "episode,flow,step,time_s,s_m,place,speed_mps,target_speed_mps,leader_gap_m,leader_speed_mps,"
               "closing_mps,ttc_s,outcome\n");
}

SceneTrace::~SceneTrace() {
  if (out_) std::fclose(out_);
}

SceneTrace::Before SceneTrace::read(const Scene& scene) {
  Before b;
  const geometry::Polyline path = geometry::Polyline::from_flat(scene.list("ego_path", kReader));
  double d = 0;
  path.project({scene.ego.x, scene.ego.y}, &b.s, &d);
  b.time = scene.time;
  b.speed = scene.ego.speed;
  b.place = place_on_path(scene, b.s);
  b.leader = leader_on(scene, path, b.s, d, kLeaderLaneTolerance, kLeaderHorizon);
  return b;
}

void SceneTrace::on_begin(const Environment& env, const void*) { before_ = read(env.scene()); }

void SceneTrace::on_step(const Environment& env, const StepView& step) {
  const Scene& after = env.scene();
  const LeaderAhead& l = before_.leader;
  const double ttc = l.found && l.closing_mps > 0 ? std::max(0.0, l.gap_m) / l.closing_mps
                                                  : std::numeric_limits<double>::infinity();
  const auto target = after.facts.find("target_speed");
  char row[512];
  std::snprintf(row, sizeof row, "%d,%d,%ld,%s,%s,%s,%s,%s,%s,%s,%s,%s,%s\n", index_, flow_, step.index,
                number(before_.time).c_str(), number(before_.s).c_str(), before_.place.c_str(),
                number(before_.speed).c_str(),
                number(target == after.facts.end() ? std::nan("") : target->second).c_str(),
                number(l.gap_m).c_str(), l.found ? number(l.speed_mps).c_str() : "",
                l.found ? number(l.closing_mps).c_str() : "", number(ttc).c_str(),
                to_string(step.result.outcome));
  rows_ += row;
  before_ = read(after);
}

void SceneTrace::finish(bool kept) {
  if (kept) std::fputs(rows_.c_str(), out_);
  rows_.clear();
  if (std::fflush(out_) != 0 || std::ferror(out_)) throw UserError(file_ + ": write failed");
}

}  // namespace priorlab
