// Traffic flows (paper Sec. V-A): 20 training and 50 test flows per scenario, each a mix of
// driver types whose SUMO vType parameters are drawn from the ranges in FACTS.md. The flows
// are generated from a fixed seed at build time (tools/make_flows.cpp) into
// <data_dir>/<scenario>/{train,test}_NN.rou.xml.
#pragma once

#include <cstdint>
#include <string>

#include "scenario.h"

namespace priorlab::env_sumo {

// The seed every flow of the project derives from; changing it changes every flow.
inline constexpr std::uint64_t kFlowSeed = 20210601;

// Route file of one flow: vTypeDistribution "drivers", the scenario's routes, one <flow> per
// route with random depart position, maximal depart speed and a random (Bernoulli) departure
// process of `vehicles_per_hour` per route.
std::string flow_xml(const Scenario& scenario, bool test_split, int index,
                     std::uint64_t seed = kFlowSeed);

// Path of a flow's file below data_dir.
std::string flow_path(const std::string& data_dir, const std::string& scenario, bool test_split,
                      int index);

}  // namespace priorlab::env_sumo
