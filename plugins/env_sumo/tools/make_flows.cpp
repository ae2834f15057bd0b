// Build-time generator of the traffic flows: make_flows DATA_DIR SCENARIO writes
// DATA_DIR/SCENARIO/{train_00..19,test_00..49}.rou.xml (the reference population) and
// DATA_DIR/SCENARIO/bernoulli/... (the light Bernoulli flows); see src/flows.h.
#include <filesystem>
#include <fstream>
#include <iostream>

#include "flows.h"
#include "scenario.h"

int main(int argc, char** argv) {
  using namespace priorlab::env_sumo;
  if (argc != 3) {
    std::cerr << "usage: make_flows DATA_DIR SCENARIO\n";
    return 2;
  }
  const Scenario* scenario = find_scenario(argv[2]);
  if (!scenario) {
    std::cerr << "make_flows: unknown scenario '" << argv[2] << "'\n";
    return 2;
  }
  std::filesystem::create_directories(std::string(argv[1]) + "/" + scenario->name + "/bernoulli");
  for (Population population : {Population::reference, Population::bernoulli}) {
    for (int split = 0; split < 2; ++split) {
      int n = split ? kTestFlows : kTrainFlows;
      for (int i = 0; i < n; ++i) {
        std::string path = flow_path(argv[1], scenario->name, population, split == 1, i);
        std::ofstream out(path);
        out << flow_xml(*scenario, population, split == 1, i);
        if (!out) {
          std::cerr << "make_flows: cannot write " << path << "\n";
          return 1;
        }
      }
    }
  }
  return 0;
}
