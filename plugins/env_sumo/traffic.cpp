// The traffic around the ego: SUMO's step with SMARTS's rules for the vehicles it keeps in play
// (re-inserted at the start of their routes when they arrive, sent round a looping route again),
// and standing vehicles that tests and tools place.
#include <algorithm>
#include <chrono>

#include <libsumo/libsumo.h>

#include "priorlab/seeds.h"
#include "sumo_env.h"
#include "sumo_internal.h"

namespace priorlab::env_sumo {

using internal::edge_of_lane;
using internal::kEgo;
using internal::micros_since;

void SumoEnv::reinsert(const std::string& id, const std::string& route, const std::string& type) {
  // As SMARTS re-inserts an arrived vehicle: at the start of its route, on a random lane of the
  // first edge, at position 0, same type; depart speed TraCI's default 0. SUMO inserts it once
  // there is room.
  auto lanes = first_edge_lanes_.find(route);
  if (lanes == first_edge_lanes_.end()) {
    lanes = first_edge_lanes_
                .emplace(route, libsumo::Edge::getLaneNumber(libsumo::Route::getEdges(route).front()))
                .first;
  }
  traffic_rng_ = splitmix64(traffic_rng_);
  int lane = static_cast<int>(traffic_rng_ % static_cast<std::uint64_t>(std::max(1, lanes->second)));
  libsumo::Vehicle::add(id, route, type, "now", std::to_string(lane), "0", "0");
  ++reinserted_;
}

void SumoEnv::advance() {
  using namespace libsumo;
  auto t0 = std::chrono::steady_clock::now();
  Simulation::step();
  last_sumo_us_ = micros_since(t0);
  if (Simulation::getDepartedNumber() > 0 && endless_) {
    for (const std::string& id : Simulation::getDepartedIDList()) {
      if (id == kEgo || std::find(standing_.begin(), standing_.end(), id) != standing_.end()) continue;
      std::string route = Vehicle::getRouteID(id);
      traffic_[id] = {route, Vehicle::getTypeID(id)};
      // SMARTS sends a vehicle on a looping route round again instead of letting it arrive.
      auto loop = loop_back_.find(route);
      if (loop == loop_back_.end()) {
        std::vector<std::string> edges = Route::getEdges(route);
        std::vector<std::string> back = Simulation::findRoute(edges.back(), edges.front()).edges;
        if (back.size() < 2) back.clear();
        loop = loop_back_.emplace(route, back).first;
      }
      if (!loop->second.empty()) looping_.push_back(id);
    }
  }
  for (const std::string& id : looping_) {
    std::vector<std::string> edges = Vehicle::getRoute(id);
    if (Vehicle::getRouteIndex(id) != static_cast<int>(edges.size()) - 1) continue;
    std::vector<std::string> next = Simulation::findRoute(edges.back(), edges.front()).edges;
    next.insert(next.end(), edges.begin() + 1, edges.end());
    Vehicle::setRoute(id, next);
  }
  if (Simulation::getArrivedNumber() > 0) {
    for (const std::string& id : Simulation::getArrivedIDList()) {
      if (id == kEgo) {
        ego_arrived_ = true;
        continue;
      }
      auto known = traffic_.find(id);
      if (endless_ && known != traffic_.end()) reinsert(id, known->second.first, known->second.second);
    }
  }
  for (const Release& r : pending_) reinsert(r.id, r.route, r.type);
  pending_.clear();
}

void SumoEnv::add_standing_vehicle(const std::string& id, const std::string& lane, double pos) {
  using namespace libsumo;
  require_active();
  std::string route = "priorlab_standing_" + id;
  Route::add(route, {edge_of_lane(lane)});
  std::string index = lane.substr(lane.rfind('_') + 1);
  Vehicle::add(id, route, "DEFAULT_VEHTYPE", "now", index, std::to_string(pos), "0");
  Vehicle::setSpeedMode(id, 0);
  Vehicle::setSpeed(id, 0.0);
  standing_.push_back(id);
}

}  // namespace priorlab::env_sumo
