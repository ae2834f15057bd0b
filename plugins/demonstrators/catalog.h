// The library's components by name, for the plugin descriptor, tools and tests.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "priorlab/abi.h"
#include "priorlab/demonstrator.h"

namespace priorlab::demonstrators {

struct CatalogEntry {
  std::string name, description, schema;
};
std::vector<CatalogEntry> catalog();
// Throws std::runtime_error for an unknown name.
std::shared_ptr<Demonstrator> make_demonstrator(const std::string& name, const nlohmann::json& config,
                                                const Context& context = {});
// One line about what a scripted demonstrator is doing (tools), "" for others.
std::string debug_state(const Demonstrator& demonstrator);

}  // namespace priorlab::demonstrators
