// A config block completed with its JSON Schema's defaults: what the host does to every block
// before a factory sees it (so a component reads its validated config with .at(), and its
// defaults are written once, in its schema). Also for a component that builds a sub-component
// itself (GAIL's ppo generator) and for programs and tests that construct components directly.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

namespace priorlab {

// Fills the schema's "default"s into `value`, recursively through objects, without overwriting.
// An absent object whose properties have defaults is created so that they appear, unless it
// has required fields (an optional block such as the manifest's "demos" stays absent).
inline void fill_schema_defaults(const nlohmann::json& schema, nlohmann::json& value) {
  if (!schema.is_object() || !value.is_object()) return;
  auto props = schema.find("properties");
  if (props == schema.end() || !props->is_object()) return;
  for (auto it = props->begin(); it != props->end(); ++it) {
    const nlohmann::json& sub = it.value();
    if (!value.contains(it.key())) {
      if (sub.is_object() && sub.contains("default")) {
        value[it.key()] = sub["default"];
      } else if (sub.is_object() && sub.value("type", nlohmann::json()) == "object" &&
                 sub.contains("properties") && !sub.contains("required")) {
        nlohmann::json nested = nlohmann::json::object();
        fill_schema_defaults(sub, nested);
        if (!nested.empty()) value[it.key()] = nested;
      }
    } else {
      fill_schema_defaults(sub, value[it.key()]);
    }
  }
}

inline nlohmann::json with_schema_defaults(const nlohmann::json& schema, nlohmann::json value) {
  fill_schema_defaults(schema, value);
  return value;
}
inline nlohmann::json with_schema_defaults(const std::string& schema_text, nlohmann::json value) {
  return with_schema_defaults(nlohmann::json::parse(schema_text), std::move(value));
}

}  // namespace priorlab
