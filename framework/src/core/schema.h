// JSON Schema (draft 7) validation with valijson, reported as JSON pointers, and defaults.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "core/json_util.h"

namespace valijson {
class Schema;
}

namespace priorlab {

struct SchemaError {
  std::string pointer;  // JSON pointer into the validated document ("" for the root)
  std::string message;
};

class Schema {
 public:
  // Throws UserError (naming `origin`) when the text is not JSON or not a usable schema.
  static Schema parse(const std::string& text, const std::string& origin);
  static Schema from_json(const json& schema, const std::string& origin);

  // The most specific problems only: a wrapper error whose children were reported is dropped.
  std::vector<SchemaError> validate(const json& value) const;
  // Fills the schema's "default"s into value, recursively through objects, without overwriting.
  json with_defaults(const json& value) const;
  const json& document() const { return *document_; }

 private:
  std::shared_ptr<const json> document_;
  std::shared_ptr<const valijson::Schema> compiled_;
};

// Prefixes each error's pointer, e.g. a component's "/lr" becomes "/train/agent/lr".
std::vector<SchemaError> prefixed(std::vector<SchemaError> errors, const std::string& prefix);

}  // namespace priorlab
