// Traffic flows (paper Sec. V-A): 20 training and 50 test flows per scenario, each a mix of
// driver types whose SUMO vType parameters are drawn from the ranges in docs/reference/paper.md,
// Traffic flows. The flows are generated from a fixed seed at build time (tools/make_flows.cpp),
// in two populations:
//   reference  <data_dir>/<scenario>/{train,test}_NN.rou.xml: the reference's route files
//              (docs/reference/paper.md, Traffic population): one vehicle per (route, driver
//              type) released at t = 0 and again every release_period_s, random depart position,
//              maximal depart speed. env_sumo re-inserts every arriving vehicle (SMARTS's endless
//              traffic).
//   bernoulli  <data_dir>/<scenario>/bernoulli/{train,test}_NN.rou.xml: one random (Bernoulli)
//              flow of vehicles_per_hour per route, no re-insertion: light traffic for tests.
// Both populations of a flow index share its driver types, parameter for parameter.
#pragma once

#include <cstdint>
#include <string>

#include "scenario.h"

namespace priorlab::env_sumo {

// The seed every flow of the project derives from; changing it changes every flow.
inline constexpr std::uint64_t kFlowSeed = 20210601;

enum class Population { reference, bernoulli };
// "reference" | "bernoulli"; throws std::runtime_error for anything else.
Population population_from_string(const std::string& name);
const char* to_string(Population population);

// Route file of one flow of the given population.
std::string flow_xml(const Scenario& scenario, Population population, bool test_split, int index,
                     std::uint64_t seed = kFlowSeed);

// Path of a flow's file below data_dir.
std::string flow_path(const std::string& data_dir, const std::string& scenario, Population population,
                      bool test_split, int index);

// The releases a reference route file lists: t = 0, P, 2P, ... below this time (s).
inline constexpr double kReleaseHorizonS = 3600.0;

}  // namespace priorlab::env_sumo
