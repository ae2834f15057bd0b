#include "sumo_env.h"

#include "judge.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <stdexcept>

#include <dlfcn.h>
#include <libsumo/libsumo.h>
#include <opencv2/imgproc.hpp>
#include <xercesc/util/PlatformUtils.hpp>

#include "flows.h"
#include "priorlab/seeds.h"
#include "sumo_internal.h"

#ifndef PRIORLAB_ENV_SUMO_DATA_DIR
#define PRIORLAB_ENV_SUMO_DATA_DIR ""
#endif

namespace priorlab::env_sumo {

using internal::edge_of_lane;
using internal::micros_since;

namespace {
// The flow a reset without one picks, and the traffic's own stream, from the episode's seed
// (fixed: changing it changes every result computed with it).
constexpr std::uint64_t flow_choice_stream(std::uint64_t episode_seed) { return splitmix64(episode_seed); }
constexpr std::uint64_t traffic_stream(std::uint64_t episode_seed) {
  return splitmix64(episode_seed ^ 0x5deece66dULL);
}
}  // namespace
namespace {

using internal::kEgo;
constexpr const char* kEgoType = "priorlab_ego";
// The ego's acceleration limits (SUMO's passenger car's, as SMARTS leaves them), m/s^2: set on its
// vehicle type and published in the scene for the drivers that plan with them.
constexpr double kEgoAccel = 2.6, kEgoDecel = 4.5;
constexpr const char* kEgoRoute = "priorlab_ego_route";
// The ego's size: SMARTS's passenger box (its VEHICLE_CONFIGS), or SUMO's passenger car.
constexpr double kSmartsLength = 3.68, kSmartsWidth = 1.47;
constexpr double kSumoLength = 5.0, kSumoWidth = 1.8;
constexpr double kMaxTarget = 10.0;
// Speed mode bits: 2 max accel, 4 max decel, 32 disregard right of way inside junctions; safe
// speed (1) and right of way (8) off, so the ego does what it is told and can collide.
constexpr int kEgoSpeedMode = 2 | 4 | 32;
// Lane-change mode 0: SUMO makes no lane change of its own for the ego (no strategic,
// cooperative, speed-gain or keep-right changes), so only the policy's commands move it across;
// those ignore others' gaps, as a driver forcing its way would.
constexpr int kEgoLaneChangeMode = 0;
// Within this distance of the end of a lane that does not lead along its route the ego has
// nowhere left to go: the episode ends off_road (SUMO would otherwise hold it there for good).
constexpr double kDeadEndReachM = 1.0;

// The simulation libsumo holds in this process and the env that loaded it last.
const SumoEnv* g_active = nullptr;

void close_at_exit() {
  try {
    if (libsumo::Simulation::isLoaded()) libsumo::Simulation::close();
  } catch (...) {
  }
}

double heading_of(double sumo_angle_deg) {
  // SUMO: degrees clockwise from north. Here: radians counter-clockwise from +x.
  return (90.0 - sumo_angle_deg) * M_PI / 180.0;
}

double wrap_angle(double a) {
  while (a > M_PI) a -= 2 * M_PI;
  while (a < -M_PI) a += 2 * M_PI;
  return a;
}

// Edge and index from a lane id "<edge>_<index>" (SUMO's naming), saving two getters per
// vehicle and step; a vehicle off any lane (teleporting) gets "" and -1.
void split_lane_id(VehicleState& v) {
  auto pos = v.lane.rfind('_');
  if (v.lane.empty() || pos == std::string::npos) {
    v.road.clear();
    v.lane_index = -1;
    return;
  }
  v.road.assign(v.lane, 0, pos);
  v.lane_index = std::atoi(v.lane.c_str() + pos + 1);
}

// A vehicle's pose (SUMO's position is the middle of the front bumper; v.length must be set),
// speed and lane from SUMO; returns its box.
Box read_vehicle(const std::string& id, VehicleState& v) {
  using libsumo::Vehicle;
  libsumo::TraCIPosition front = Vehicle::getPosition(id);
  v.heading = heading_of(Vehicle::getAngle(id));
  v.x = front.x - 0.5 * v.length * std::cos(v.heading);
  v.y = front.y - 0.5 * v.length * std::sin(v.heading);
  v.speed = Vehicle::getSpeed(id);
  v.lane = Vehicle::getLaneID(id);
  split_lane_id(v);
  return {v.x, v.y, v.heading, v.length, v.width};
}

// SUMO initialises Xerces (XMLPlatformUtils::Initialize) when it loads a simulation and
// terminates it when it closes one, so every reset rebuilt Xerces' static tables: a good part of
// Simulation::load (docs/env_sumo.md has the figures). Xerces counts its initialisations and builds the
// tables only on the first, so one reference held for the process's lifetime leaves SUMO's own calls as
// counter increments. The parse itself is unchanged (same episodes).
void hold_xml_parser() {
  static const bool held = [] {
    xercesc::XMLPlatformUtils::Initialize();
    return true;
  }();
  (void)held;
}

}  // namespace

std::string default_data_dir() {
  // The library this code is in: lib/priorlab/plugins/libpriorlab_env_sumo.so in a build tree
  // and in an install alike, with the data at share/priorlab/env_sumo beside lib/.
  Dl_info info{};
  if (::dladdr(reinterpret_cast<void*>(&default_data_dir), &info) && info.dli_fname) {
    std::error_code ec;
    auto dir = std::filesystem::path(info.dli_fname).parent_path() / ".." / ".." / ".." / "share" /
               "priorlab" / "env_sumo";
    if (std::filesystem::exists(dir / "left_turn.net.xml", ec)) return dir.lexically_normal().string();
  }
  return PRIORLAB_ENV_SUMO_DATA_DIR;  // linked into a test executable
}

Parameters<SumoEnvConfig> SumoEnvConfig::parameters(const Scenario& s) {
  using C = SumoEnvConfig;
  Parameters<C> p(s.name);
  p.choice("reward", &C::reward, "sparse", {"sparse", "shaped"},
           "sparse: +1 goal, -1 collision/off-road; shaped: + 0.001 x speed");
  p.choice(
      "traffic", &C::traffic, "reference", {"reference", "bernoulli"},
      "reference: the reference's endless population (one vehicle per route and driver type at t = 0 and "
      "periodically, arrivals re-inserted); bernoulli: light 100 veh/h random flows per route, no "
      "re-insertion");
  p.number("warmup_s", &C::warmup_s, s.warmup_s, Range::at_least(0), "s of traffic before the ego enters");
  p.number("time_limit_s", &C::time_limit_s, s.time_limit_s, Range::above(0),
           "episode cap in s (a truncation); max_episode_steps = 10 x this");
  p.number("traffic_scale", &C::traffic_scale, 1.0, Range::at_least(0),
           "SUMO --scale of the route file (either population); 0: no traffic");
  p.boolean("gui", &C::gui, false, "watch in sumo-gui (in process)");
  p.number("gui_delay_ms", &C::gui_delay_ms, 100, Range::at_least(0), "sumo-gui's delay per step, ms");
  p.text("data_dir", &C::data_dir, "", "folder of the .net.xml and flows; empty: the build's");
  p.integer("lane_change_hold_steps", &C::lane_change_hold_steps, 3, Range::at_least(1),
            "consecutive steps a lane-change command must be held");
  p.number("lane_change_duration_s", &C::lane_change_duration_s, 1.0, Range::at_least(0),
           "s the ego's lane change takes once started (0: instantaneous)");
  p.number("traffic_lane_change_duration_s", &C::traffic_lane_change_duration_s, 3.0, Range::at_least(0),
           "SUMO --lanechange.duration for the traffic (SMARTS sets 3 s)");
  p.choice(
      "vehicle_boxes", &C::vehicle_boxes, "smarts", {"smarts", "sumo"},
      "smarts: every vehicle drawn and collision-tested as SMARTS's 3.68 x 1.47 m passenger box, collisions "
      "by the boxes alone (the ego is that size in SUMO too); sumo: SUMO's 5 x 1.8 m cars and SUMO's "
      "collision list beside the box test");
  p.boolean(
      "box_collision_check", &C::box_collision_check, true,
      "with vehicle_boxes sumo: also test the ego box against neighbour boxes (with smarts the boxes always "
      "decide)");
  return p;
}

SumoEnvConfig SumoEnvConfig::from_json(const std::string& scenario, const nlohmann::json& config) {
  const Scenario* s = find_scenario(scenario);
  if (!s) throw UserError("env_sumo: unknown scenario '" + scenario + "' (known: left_turn, roundabout)");
  return parameters(*s).bind(config);
}

std::string config_schema(const Scenario& s) { return SumoEnvConfig::parameters(s).schema(s.name).dump(); }

SumoEnv::SumoEnv(const std::string& scenario, const SumoEnvConfig& config, const Context& context)
    : scenario_(find_scenario(scenario)), config_(config), context_(context) {
  if (!scenario_) {
    throw std::runtime_error("env_sumo: unknown scenario '" + scenario + "' (known: left_turn, roundabout)");
  }
  setenv("SUMO_HOME", "/usr/share/sumo", 0);
  data_dir_ = config_.data_dir.empty() ? default_data_dir() : config_.data_dir;
  net_file_ = data_dir_ + "/" + scenario_->name + ".net.xml";
  if (!std::filesystem::exists(net_file_)) {
    throw std::runtime_error("env_sumo: missing SUMO network " + net_file_ +
                             " (build the target priorlab_env_sumo or set data_dir)");
  }
  endless_ = population_from_string(config_.traffic) == Population::reference;
  if (config_.traffic_scale > 0) {
    std::string first =
        flow_path(data_dir_, scenario_->name, population_from_string(config_.traffic), false, 0);
    if (!std::filesystem::exists(first)) {
      throw std::runtime_error("env_sumo: missing SUMO flow file " + first +
                               " (build the target priorlab_env_sumo or set data_dir)");
    }
  }
  warmup_s_ = config_.warmup_s;
  const double time_limit = config_.time_limit_s;

  spec_.name = scenario_->name;
  spec_.obs_shape = {BevRenderer::kSize, BevRenderer::kSize, 9};
  spec_.obs_dtype = DType::uint8;
  spec_.action_dim = 2;
  // Raw units of the demonstrations: target speed in m/s, lane change -1 left .. +1 right.
  spec_.action_low = {0.0f, -1.0f};
  spec_.action_high = {10.0f, 1.0f};
  spec_.action_names = {"target_speed_mps", "lane_change"};
  spec_.max_episode_steps = static_cast<int>(std::lround(time_limit / kStepSeconds));
  spec_.step_seconds = kStepSeconds;
  spec_.train_flows = kTrainFlows;
  spec_.test_flows = kTestFlows;

  for (auto& f : frames_) f = cv::Mat(BevRenderer::kSize, BevRenderer::kSize, CV_8UC3);
  // The task's part of the scene (the README's "Scene"): what the drivers written for it read.
  scene_.names = scenario_->names;
  scene_.names["ego_route"] = scenario_->ego_route;
  scene_.facts = scenario_->facts;
  scene_.lists["ego_path"] = scenario_->ego_path;
  scene_.facts["ego_max_accel"] = kEgoAccel;
  scene_.facts["ego_max_decel"] = kEgoDecel;
  static const bool registered = (std::atexit(close_at_exit), true);
  (void)registered;
}

SumoEnv::~SumoEnv() {
  if (g_active == this) g_active = nullptr;
}

void SumoEnv::close() {
  if (g_active == this) {
    g_active = nullptr;
    try {
      if (libsumo::Simulation::isLoaded()) libsumo::Simulation::close();
    } catch (...) {
    }
  }
  done_ = true;
}

void SumoEnv::require_active() const {
  if (g_active != this) {
    throw std::runtime_error(
        "env_sumo: another environment reset the process's SUMO simulation since; reset first");
  }
}

void SumoEnv::load_simulation(const ResetOptions& options) {
  int n = options.split == Split::train ? kTrainFlows : kTestFlows;
  if (options.flow >= n) {
    throw std::runtime_error("env_sumo: flow " + std::to_string(options.flow) +
                             " out of range: " + to_string(options.split) + " has " + std::to_string(n));
  }
  flow_ = options.flow >= 0 ? options.flow : static_cast<int>(flow_choice_stream(options.seed) % n);

  std::vector<std::string> args = {"-n", net_file_};
  if (config_.traffic_scale > 0) {
    std::string routes = flow_path(data_dir_, scenario_->name, population_from_string(config_.traffic),
                                   options.split == Split::test, flow_);
    if (!std::filesystem::exists(routes))
      throw std::runtime_error("env_sumo: missing SUMO flow file " + routes);
    args.insert(args.end(), {"-r", routes, "--scale", std::to_string(config_.traffic_scale)});
  }
  char lc_duration[32];
  std::snprintf(lc_duration, sizeof lc_duration, "%g", config_.traffic_lane_change_duration_s);
  // SMARTS's options (docs/reference/paper.md, Traffic population): no teleports, collisions
  // checked in junctions too. With SMARTS's boxes the boxes alone decide collisions, as in SMARTS,
  // so SUMO's own detection is off ("none", SMARTS's setting, which also saves its cost); with
  // SUMO's sizes its collision list is read, which needs "warn" ("none" disables detection).
  args.insert(args.end(), {"--step-length",
                           "0.1",
                           "--begin",
                           "0",
                           "--seed",
                           std::to_string(options.seed % 2147483647ull),
                           "--time-to-teleport",
                           "-1",
                           "--collision.action",
                           smarts_boxes() ? "none" : "warn",
                           "--collision.check-junctions",
                           "true",
                           "--collision.mingap-factor",
                           "0",
                           "--lanechange.duration",
                           lc_duration,
                           "--no-step-log",
                           "true",
                           "--no-warnings",
                           "true",
                           "--duration-log.disable",
                           "true",
                           "--xml-validation",
                           "never",
                           "--xml-validation.net",
                           "never"});
  if (config_.gui) {
    args.insert(args.end(), {"--start", "true", "--quit-on-end", "true", "--delay",
                             std::to_string(config_.gui_delay_ms)});
  }
  hold_xml_parser();
  try {
    if (libsumo::Simulation::isLoaded()) {
      libsumo::Simulation::load(args);
    } else {
      args.insert(args.begin(), config_.gui ? "sumo-gui" : "sumo");
      libsumo::Simulation::start(args);
    }
  } catch (const std::exception& e) {
    throw std::runtime_error(std::string("env_sumo: SUMO failed to load ") + net_file_ + ": " + e.what());
  }
  g_active = this;
}

void SumoEnv::read_road_geometry() {
  roads_ = RoadGeometry();
  double xmin = 1e300, ymin = 1e300, xmax = -1e300, ymax = -1e300;
  auto extend = [&](double x, double y) {
    xmin = std::min(xmin, x), xmax = std::max(xmax, x);
    ymin = std::min(ymin, y), ymax = std::max(ymax, y);
  };
  for (const std::string& id : libsumo::Lane::getIDList()) {
    RoadGeometry::Lane lane;
    lane.id = id;
    lane.edge = edge_of_lane(id);
    lane.width = libsumo::Lane::getWidth(id);
    for (const auto& p : libsumo::Lane::getShape(id).value) {
      lane.shape.emplace_back(p.x, p.y);
      extend(p.x, p.y);
    }
    roads_.lanes.push_back(std::move(lane));
  }
  for (const std::string& id : libsumo::Junction::getIDList()) {
    std::vector<Point2> outline;
    for (const auto& p : libsumo::Junction::getShape(id).value) {
      outline.emplace_back(p.x, p.y);
      extend(p.x, p.y);
    }
    roads_.junctions.push_back(std::move(outline));
  }
  roads_.xmin = xmin - 2, roads_.xmax = xmax + 2, roads_.ymin = ymin - 2, roads_.ymax = ymax + 2;
  bev_.build(roads_);
  geometry_ready_ = true;
}

void SumoEnv::find_dead_end_lanes() {
  dead_end_lanes_.clear();
  const auto& route = scenario_->ego_route;
  for (std::size_t i = 0; i + 1 < route.size(); ++i) {
    for (int l = 0; l < libsumo::Edge::getLaneNumber(route[i]); ++l) {
      std::string lane = route[i] + "_" + std::to_string(l);
      bool leads_on = false;
      for (const auto& link : libsumo::Lane::getLinks(lane))
        leads_on |= edge_of_lane(link.approachedLane) == route[i + 1];
      if (!leads_on) dead_end_lanes_[lane] = libsumo::Lane::getLength(lane);
    }
  }
}

// The ego's vehicle type (its limits, box and colour) and its route.
void SumoEnv::define_ego_type() {
  using namespace libsumo;
  const Scenario& s = *scenario_;
  VehicleType::copy("DEFAULT_VEHTYPE", kEgoType);
  VehicleType::setAccel(kEgoType, kEgoAccel);
  VehicleType::setDecel(kEgoType, kEgoDecel);
  VehicleType::setLength(kEgoType, smarts_boxes() ? kSmartsLength : kSumoLength);
  VehicleType::setWidth(kEgoType, smarts_boxes() ? kSmartsWidth : kSumoWidth);
  VehicleType::setMaxSpeed(kEgoType, kMaxTarget);
  VehicleType::setColor(kEgoType, TraCIColor(210, 30, 30));
  // The ego's own lane-change duration: SUMO's continuous lane changes move a vehicle across at
  // its type's maxSpeedLat where that is set, instead of the global --lanechange.duration.
  const double lane_width = 3.2;
  VehicleType::setMaxSpeedLat(
      kEgoType, config_.lane_change_duration_s > 0 ? lane_width / config_.lane_change_duration_s : 100.0);
  Route::add(kEgoRoute, s.ego_route);
}

void SumoEnv::insert_ego() {
  using namespace libsumo;
  const Scenario& s = *scenario_;
  // Clear the ego's insertion spot on its lane so that SUMO's insertion checks (leader and
  // follower gaps) do not delay it; Vehicle::add inserts during the next step, so clear and
  // step until it is in (vehicles departing in that same step can still block it). The cleared
  // vehicles re-enter at the start of their routes after the next step: nothing drains.
  const std::string ego_lane = s.ego_route.front() + "_" + std::to_string(s.ego_depart_lane);
  auto clear_spot = [&] {
    for (const std::string& id : Vehicle::getIDList()) {
      if (id == kEgo || Vehicle::getLaneID(id) != ego_lane) continue;
      double pos = Vehicle::getLanePosition(id);
      if (pos > s.ego_depart_pos - 40 && pos < s.ego_depart_pos + 15) {
        pending_.push_back({id, Vehicle::getRouteID(id), Vehicle::getTypeID(id)});
        traffic_.erase(id);
        Vehicle::remove(id);
      }
    }
  };
  clear_spot();
  Vehicle::add(kEgo, kEgoRoute, kEgoType, "now", std::to_string(s.ego_depart_lane),
               std::to_string(s.ego_depart_pos), "0");
  Vehicle::setSpeedMode(kEgo, kEgoSpeedMode);
  Vehicle::setLaneChangeMode(kEgo, kEgoLaneChangeMode);
  Vehicle::setSpeed(kEgo, 0.0);
  for (int attempt = 0; attempt < 20; ++attempt) {
    advance();
    refresh_vehicle_list();
    if (ego_present_) break;
    clear_spot();
  }
  if (!ego_present_) throw std::runtime_error("env_sumo: SUMO did not insert the ego vehicle");
}

void SumoEnv::reset(const ResetOptions& options, void* obs) {
  using namespace libsumo;
  load_simulation(options);
  if (!geometry_ready_) {
    read_road_geometry();
    find_dead_end_lanes();
  }
  traffic_.clear();
  pending_.clear();
  looping_.clear();
  standing_.clear();
  reinserted_ = 0;
  traffic_rng_ = traffic_stream(options.seed);
  ego_arrived_ = false;

  define_ego_type();
  const int warmup_steps = static_cast<int>(std::lround(warmup_s_ / kStepSeconds));
  for (int i = 0; i < warmup_steps; ++i) advance();
  insert_ego();

  const Scenario& s = *scenario_;
  ego_t0_ = Simulation::getTime();
  route_s0_ = Vehicle::getLanePosition(kEgo) - Vehicle::getDistance(kEgo);
  conflict_s_ = Lane::getLength(s.conflict_edge + "_0");
  goal_s_ = Vehicle::getLanePosition(kEgo) + Vehicle::getDrivingDistance(kEgo, s.goal_edge, s.goal_pos);
  ego_lane_count_ = Edge::getLaneNumber(s.ego_route.front());

  steps_ = 0;
  done_ = false;
  target_speed_ = 0;
  lane_command_ = 0, lane_held_ = 0;
  read_state();
  prev_speed_ = scene_.ego.speed;
  prev_accel_ = 0;
  accel_ = 0;
  prev_heading_ = scene_.ego.heading;
  render_frame();
  // A new episode's stack starts as zeros before its first frame, as the reference's does.
  for (int k = 0; k < 3; ++k) {
    if (k != newest_) frames_[k].setTo(cv::Scalar(0, 0, 0));
  }
  write_observation(obs);
}

void SumoEnv::refresh_vehicle_list() {
  using namespace libsumo;
  std::vector<std::string> ids = Vehicle::getIDList();
  std::vector<Tracked> next;
  next.reserve(ids.size());
  ego_present_ = false;
  for (std::string& id : ids) {
    if (id == kEgo) {
      ego_present_ = true;
      continue;
    }
    auto known = std::find_if(tracked_.begin(), tracked_.end(), [&](const Tracked& t) { return t.id == id; });
    if (known != tracked_.end()) {
      next.push_back(std::move(*known));
    } else {
      Tracked t;
      t.length = smarts_boxes() ? kSmartsLength : Vehicle::getLength(id);
      t.width = smarts_boxes() ? kSmartsWidth : Vehicle::getWidth(id);
      t.id = std::move(id);
      next.push_back(std::move(t));
    }
  }
  tracked_ = std::move(next);
  scene_.others.resize(tracked_.size());
  other_boxes_.resize(tracked_.size());
  for (std::size_t i = 0; i < tracked_.size(); ++i) {
    scene_.others[i].id = tracked_[i].id;
    scene_.others[i].length = tracked_[i].length;
    scene_.others[i].width = tracked_[i].width;
  }
}

void SumoEnv::read_state() {
  using namespace libsumo;
  // Only departures and arrivals change the set of vehicles (collisions only warn).
  if (Simulation::getDepartedNumber() > 0 || Simulation::getArrivedNumber() > 0 ||
      Simulation::getStartingTeleportNumber() > 0) {
    refresh_vehicle_list();
  }
  for (std::size_t i = 0; i < tracked_.size(); ++i) {
    other_boxes_[i] = read_vehicle(tracked_[i].id, scene_.others[i]);
  }
  scene_.facts["target_speed"] = target_speed_;
  if (!ego_present_) return;
  VehicleState& e = scene_.ego;
  e.id = kEgo;
  e.length = smarts_boxes() ? kSmartsLength : kSumoLength;
  e.width = smarts_boxes() ? kSmartsWidth : kSumoWidth;
  ego_box_ = read_vehicle(kEgo, e);
  accel_ = Vehicle::getAcceleration(kEgo);
  ego_lane_pos_ = Vehicle::getLanePosition(kEgo);
  ego_odometer_ = Vehicle::getDistance(kEgo);
  double s = route_s0_ + ego_odometer_;
  scene_.time = Simulation::getTime() - ego_t0_;
  scene_.facts["distance_to_conflict"] = conflict_s_ - s;
  scene_.facts["distance_to_goal"] = goal_s_ - s;
}

void SumoEnv::render_frame() {
  newest_ = (newest_ + 1) % 3;
  bev_.draw(ego_box_, other_boxes_, frames_[newest_]);
}

void SumoEnv::write_observation(void* obs) const {
  // HWC with the three frames interleaved per pixel, oldest first. Each 3-byte pixel moves as
  // one 4-byte copy whose spare byte the next copy overwrites; the last pixel moves bytewise so
  // that nothing is read or written past the ends.
  auto* out = static_cast<std::uint8_t*>(obs);
  const std::uint8_t* f[3];
  for (int k = 0; k < 3; ++k) f[k] = frames_[(newest_ + 1 + k) % 3].ptr<std::uint8_t>();
  const int pixels = BevRenderer::kSize * BevRenderer::kSize;
  for (int p = 0; p < pixels - 1; ++p, out += 9) {
    std::memcpy(out, f[0] + 3 * p, 4);
    std::memcpy(out + 3, f[1] + 3 * p, 4);
    std::memcpy(out + 6, f[2] + 3 * p, 4);
  }
  for (int k = 0; k < 3; ++k) std::memcpy(out + 3 * k, f[k] + 3 * (pixels - 1), 3);
}

// Action -> target speed and lane-change command. A NaN is a broken policy, never a command: it
// is refused here as the host's episode loop refuses it (a silent default would hide it).
void SumoEnv::apply_action(const float* action) {
  using namespace libsumo;
  for (int d = 0; d < 2; ++d)
    if (!std::isfinite(action[d]))
      throw std::invalid_argument("env_sumo: action[" + std::to_string(d) + "] is not finite");
  const float a0 = action[0], a1 = action[1];
  target_speed_ = std::clamp((static_cast<double>(a0) + 1.0) * 5.0, 0.0, kMaxTarget);
  int command = a1 < -1.0f / 3 ? +1 : (a1 > 1.0f / 3 ? -1 : 0);  // +1: left (higher index)
  lane_held_ = (command != 0 && command == lane_command_) ? lane_held_ + 1 : (command != 0);
  lane_command_ = command;

  Vehicle::setSpeed(kEgo, target_speed_);
  if (lane_held_ >= config_.lane_change_hold_steps) {
    int lanes = Edge::getLaneNumber(scene_.ego.road);
    int target = scene_.ego.lane_index + command;
    // Beyond the road's edge there is no lane to change to: the command is ignored.
    if (!scene_.ego.road.empty() && scene_.ego.road[0] != ':' && target >= 0 && target < lanes) {
      Vehicle::changeLane(kEgo, target, 2.0);
    }
    lane_held_ = 0;
  }
}

bool SumoEnv::ego_collided() const {
  using namespace libsumo;
  bool collided = false;
  // SMARTS judges collisions by its boxes alone; SUMO's list sees its own 5 m cars.
  if (ego_present_ && !smarts_boxes() && Simulation::getCollidingVehiclesNumber() > 0) {
    for (const std::string& id : Simulation::getCollidingVehiclesIDList()) collided |= id == kEgo;
  }
  if (ego_present_ && !collided && (config_.box_collision_check || smarts_boxes())) {
    for (const Box& b : other_boxes_) {
      if (geometry::overlap(ego_box_, b)) return true;
    }
  }
  return collided;
}

// What judge() decides the step's outcome and reward from: the rules are SumoEnv's facts, not
// SUMO's.
StepFacts SumoEnv::step_facts(bool collided) const {
  StepFacts facts;
  facts.collided = collided;
  facts.ego_present = ego_present_;
  facts.ego_arrived = ego_arrived_;
  facts.at_goal =
      ego_present_ && scene_.ego.road == scenario_->goal_edge && ego_lane_pos_ >= scenario_->goal_pos;
  if (ego_present_)
    if (auto dead = dead_end_lanes_.find(scene_.ego.lane); dead != dead_end_lanes_.end())
      facts.at_dead_end = ego_lane_pos_ >= dead->second - kDeadEndReachM;
  facts.steps = steps_;
  facts.max_steps = spec_.max_episode_steps;
  facts.speed = ego_present_ ? scene_.ego.speed : 0.0;
  facts.shaped = config_.reward == "shaped";
  return facts;
}

// The ego's speed, acceleration, jerk, yaw rate and curvature after the step (the dynamics
// series of the eval stage), remembered for the next step's differences.
Dynamics SumoEnv::step_dynamics() {
  Dynamics d;
  d.valid = ego_present_;
  if (ego_present_) {
    const double speed = scene_.ego.speed;
    d.speed = speed;
    d.accel = accel_;
    d.jerk = (accel_ - prev_accel_) / kStepSeconds;
    d.yaw_rate = wrap_angle(scene_.ego.heading - prev_heading_) / kStepSeconds;
    d.curvature = speed > 0.1 ? d.yaw_rate / speed : 0.0;
    prev_speed_ = speed, prev_accel_ = accel_, prev_heading_ = scene_.ego.heading;
  }
  return d;
}

StepResult SumoEnv::step(const float* action, void* obs) {
  require_active();
  if (done_) throw std::runtime_error("env_sumo: step after the episode ended; reset first");
  apply_action(action);
  advance();
  read_state();
  sumo_us_ += last_sumo_us_;
  const bool collided = ego_collided();

  auto t1 = std::chrono::steady_clock::now();
  render_frame();
  write_observation(obs);
  render_us_ += micros_since(t1);
  ++profiled_steps_;
  // Traffic actually in the network (inserted, not waiting to be), during the ego's episode.
  vehicles_sum_ += static_cast<double>(tracked_.size());
  vehicles_max_ = std::max(vehicles_max_, static_cast<long>(tracked_.size()));
  ++steps_;

  StepResult result = judge(step_facts(collided));
  done_ = result.done();
  result.dynamics = step_dynamics();
  return result;
}

std::map<std::string, double> SumoEnv::profile() const {
  if (profiled_steps_ == 0)
    return {{"sumo_step_us", 0.0}, {"render_us", 0.0}, {"vehicles_mean", 0.0}, {"vehicles_max", 0.0}};
  return {{"sumo_step_us", sumo_us_ / profiled_steps_},
          {"render_us", render_us_ / profiled_steps_},
          {"vehicles_mean", vehicles_sum_ / profiled_steps_},
          {"vehicles_max", static_cast<double>(vehicles_max_)}};
}

void SumoEnv::reset_profile() {
  sumo_us_ = render_us_ = vehicles_sum_ = 0;
  profiled_steps_ = vehicles_max_ = 0;
}

}  // namespace priorlab::env_sumo
