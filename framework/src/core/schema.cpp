#include "core/schema.h"

#include "priorlab/schema_defaults.h"

#include <algorithm>
#include <regex>

#include <valijson/adapters/nlohmann_json_adapter.hpp>
#include <valijson/schema.hpp>
#include <valijson/schema_parser.hpp>
#include <valijson/validation_results.hpp>
#include <valijson/validator.hpp>

namespace priorlab {
namespace {

std::string escape_pointer_token(const std::string& token) {
  std::string out;
  for (char c : token) {
    if (c == '~')
      out += "~0";
    else if (c == '/')
      out += "~1";
    else
      out += c;
  }
  return out;
}

// valijson's context is {"<root>", "[train]", "[steps]", "[0]"}: strip the brackets.
std::vector<std::string> context_tokens(const std::vector<std::string>& context) {
  std::vector<std::string> tokens;
  for (const auto& part : context) {
    if (part == "<root>") continue;
    if (part.size() >= 2 && part.front() == '[' && part.back() == ']')
      tokens.push_back(part.substr(1, part.size() - 2));
    else
      tokens.push_back(part);
  }
  return tokens;
}

std::string join_pointer(const std::vector<std::string>& tokens) {
  std::string out;
  for (const auto& t : tokens) out += "/" + escape_pointer_token(t);
  return out;
}

// The subschema that governs the value at `tokens`, following properties / items /
// additionalProperties; nullptr when the walk leaves what a simple schema can tell.
const json* schema_at(const json& schema, const std::vector<std::string>& tokens) {
  const json* node = &schema;
  for (const auto& token : tokens) {
    if (!node->is_object()) return nullptr;
    if (node->contains("properties") && (*node)["properties"].contains(token)) {
      node = &(*node)["properties"][token];
    } else if (node->contains("items") && (*node)["items"].is_object()) {
      node = &(*node)["items"];
    } else if (node->contains("additionalProperties") && (*node)["additionalProperties"].is_object()) {
      node = &(*node)["additionalProperties"];
    } else {
      return nullptr;
    }
  }
  return node;
}

const json* value_at(const json& value, const std::vector<std::string>& tokens) {
  const json* node = &value;
  for (const auto& token : tokens) {
    if (node->is_object()) {
      auto it = node->find(token);
      if (it == node->end()) return nullptr;
      node = &*it;
    } else if (node->is_array()) {
      std::size_t index = 0;
      try {
        index = std::stoul(token);
      } catch (...) {
        return nullptr;
      }
      if (index >= node->size()) return nullptr;
      node = &(*node)[index];
    } else {
      return nullptr;
    }
  }
  return node;
}

std::string json_type_name(const json& v) {
  if (v.is_null()) return "null";
  if (v.is_boolean()) return "boolean";
  if (v.is_number_integer()) return "integer";
  if (v.is_number()) return "number";
  if (v.is_string()) return "string";
  if (v.is_array()) return "array";
  return "object";
}

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

// Rewrites valijson's wording into what a manifest author wants to read.
SchemaError describe(const json& schema, const json& value, std::vector<std::string> tokens,
                     std::string message) {
  static const std::regex unknown_re(
      "Object contains a property that could not be validated using 'properties' or "
      "'additionalProperties' constraints: '(.*)'\\.");
  static const std::regex missing_re("Missing required property '(.*)'\\.");
  static const std::regex trailing_zeros("([0-9])\\.0+\\b");
  std::smatch m;
  const json* sub = schema_at(schema, tokens);
  const json* val = value_at(value, tokens);
  if (std::regex_match(message, m, unknown_re)) {
    std::string key = m[1];
    std::string hint;
    if (sub && sub->contains("properties")) {
      std::size_t best = 3;
      for (auto it = (*sub)["properties"].begin(); it != (*sub)["properties"].end(); ++it) {
        std::size_t d = edit_distance(key, it.key());
        if (d < best) {
          best = d;
          hint = it.key();
        }
      }
    }
    tokens.push_back(key);
    message = "unknown property '" + key + "'" + (hint.empty() ? "" : " (did you mean '" + hint + "'?)");
  } else if (std::regex_match(message, m, missing_re)) {
    message = "missing required property '" + std::string(m[1]) + "'";
  } else if (message.rfind("Value type not permitted", 0) == 0 && sub && sub->contains("type")) {
    const json& t = (*sub)["type"];
    std::string expected = t.is_string() ? t.get<std::string>() : t.dump();
    message = "expected " + expected + ", got " + (val ? json_type_name(*val) : "nothing");
    if (val && !val->is_object() && !val->is_array()) message += " " + val->dump();
  } else if (message.rfind("Failed to match against any enum values", 0) == 0 && sub &&
             sub->contains("enum")) {
    message = (val ? val->dump() + " is not one of " : "must be one of ") + (*sub)["enum"].dump();
  } else if (message.rfind("Failed to match regex", 0) == 0 && sub && sub->contains("pattern")) {
    // A schema may say in words what its pattern asks; the value is quoted as JSON, so a line
    // break in it stays on the message's one line.
    if (sub->contains("x-priorlab-pattern-says") && (*sub)["x-priorlab-pattern-says"].is_string())
      message = "must be " + (*sub)["x-priorlab-pattern-says"].get<std::string>() +
                (val && val->is_string()
                     ? ", got " + val->dump(-1, ' ', false, json::error_handler_t::replace).substr(0, 120)
                     : "");
    else
      message = "does not match the pattern " + (*sub)["pattern"].dump();
  } else {
    message = std::regex_replace(message, trailing_zeros, "$1");
    if (!message.empty() && message.back() == '.') message.pop_back();
    if (!message.empty()) message[0] = static_cast<char>(std::tolower(message[0]));
    if (val && !val->is_object() && !val->is_array() &&
        (message.rfind("expected number", 0) == 0 || message.rfind("string should", 0) == 0))
      message += ", got " + val->dump();
  }
  return {join_pointer(tokens), message};
}

}  // namespace

Schema Schema::parse(const std::string& text, const std::string& origin) {
  json doc;
  try {
    doc = json::parse(text);
  } catch (const json::parse_error& e) {
    throw UserError(origin + ": config schema is not valid JSON: " + e.what());
  }
  return from_json(doc, origin);
}

Schema Schema::from_json(const json& schema, const std::string& origin) {
  Schema out;
  auto document = std::make_shared<json>(schema);
  auto compiled = std::make_shared<valijson::Schema>();
  try {
    valijson::SchemaParser parser(valijson::SchemaParser::kDraft7);
    valijson::adapters::NlohmannJsonAdapter adapter(*document);
    parser.populateSchema(adapter, *compiled);
  } catch (const std::exception& e) {
    throw UserError(origin + ": not a usable JSON Schema: " + e.what());
  }
  out.document_ = document;
  out.compiled_ = compiled;
  return out;
}

std::vector<SchemaError> Schema::validate(const json& value) const {
  valijson::Validator validator(valijson::Validator::kStrongTypes);
  valijson::ValidationResults results;
  valijson::adapters::NlohmannJsonAdapter adapter(value);
  if (validator.validate(*compiled_, adapter, &results)) return {};
  struct Raw {
    std::vector<std::string> tokens;
    std::string message;
  };
  std::vector<Raw> raw;
  valijson::ValidationResults::Error error;
  while (results.popError(error)) raw.push_back({context_tokens(error.context), error.description});
  std::vector<SchemaError> out;
  for (std::size_t i = 0; i < raw.size(); ++i) {
    // A wrapper ("failed to validate property X") adds nothing once X's own error is listed.
    bool has_child = false;
    for (std::size_t j = 0; j < raw.size() && !has_child; ++j) {
      if (j == i || raw[j].tokens.size() <= raw[i].tokens.size()) continue;
      has_child = std::equal(raw[i].tokens.begin(), raw[i].tokens.end(), raw[j].tokens.begin());
    }
    bool wrapper = raw[i].message.rfind("Failed to validate against schema associated", 0) == 0 ||
                   raw[i].message.rfind("Failed to validate item #", 0) == 0;
    if (has_child && wrapper) continue;
    if (has_child && raw[i].message.rfind("Failed to validate", 0) == 0) continue;
    SchemaError e = describe(*document_, value, raw[i].tokens, raw[i].message);
    bool duplicate = std::any_of(out.begin(), out.end(), [&](const SchemaError& o) {
      return o.pointer == e.pointer && o.message == e.message;
    });
    if (!duplicate) out.push_back(e);
  }
  return out;
}

json Schema::with_defaults(const json& value) const { return with_schema_defaults(*document_, value); }

std::vector<SchemaError> prefixed(std::vector<SchemaError> errors, const std::string& prefix) {
  for (auto& e : errors) e.pointer = prefix + e.pointer;
  return errors;
}

}  // namespace priorlab
