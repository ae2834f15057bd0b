// Reference documentation generated from the schemas, so that it cannot drift from them:
// `priorlab docs manifest` (the manifest schema) and `priorlab docs components` (every loaded
// component's config schema). tests/ checks that docs/reference/ holds exactly this output.
#pragma once

#include <string>

#include "core/json_util.h"
#include "core/plugin_registry.h"

namespace priorlab {

// A markdown table of a schema's properties, recursively: path, type, default, description.
std::string schema_table(const json& schema, const std::string& root = "");
std::string manifest_reference();
std::string components_reference(const PluginRegistry& registry);

}  // namespace priorlab
