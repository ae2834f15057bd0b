// Reference documentation generated from the schemas, so that it cannot drift from them:
// `priorlab docs manifest` (the manifest schema) and `priorlab docs components` (every loaded
// component's config schema). tests/ checks that docs/reference/ holds exactly this output.
#pragma once

#include <string>
#include <vector>

#include "core/json_util.h"
#include "core/plugin_registry.h"

namespace priorlab {

// A markdown table of a schema's properties, recursively: path, type, default, description.
std::string schema_table(const json& schema, const std::string& root = "");
std::string manifest_reference();
std::string components_reference(const PluginRegistry& registry);

// A plugin README's parameter tables: each block from a line "<!-- parameters KIND/NAME -->" to
// a line "<!-- /parameters -->" holds schema_table of that loaded component, so that a README
// shows the defaults and ranges its component declares and no copy of them. Returns `text` with
// every block's table regenerated; throws UserError naming `origin` for a block that is not
// closed or names a component that is not loaded.
std::string with_parameter_tables(const std::string& text, const PluginRegistry& registry,
                                  const std::string& origin);
// The KIND/NAME of each parameter block in `text`, in order.
std::vector<std::string> parameter_table_names(const std::string& text);

}  // namespace priorlab
