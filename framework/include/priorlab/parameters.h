// One declared table of a component's parameters (OMPL's ParamSet, in a JSON Schema's words): each
// row a key, the field of the component's config struct it sets, its default, its range and its
// description. The component's JSON Schema, its binding from a config block and the tables of
// its documentation all come from this one table, so that no default lives in two places:
//
//   struct Config { double gap_s; int key_interval_steps; };
//   Parameters<Config> p("left_turn_aggressive");
//   p.number("gap_s", &Config::gap_s, 1.0, Range::between(0, 10), "s a vehicle may at least ...");
//   p.integer("key_interval_steps", &Config::key_interval_steps, 3, Range::between(1, 20), "...");
//   descriptor.config_schema = p.schema("left_turn_aggressive").dump();
//   Config c = p.bind(config);  // in the factory
//
// bind() checks each value against its row as the schema does (type, range, choices, unknown
// keys), so that a component built directly (in a tool or a test, without the host's
// validation) gets the same one-line reasons, naming the component and the key.
#pragma once

#include <cmath>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "priorlab/user_error.h"

namespace priorlab {

// A number's allowed interval; an end left out is open.
struct Range {
  std::optional<double> min, max;
  bool min_exclusive = false, max_exclusive = false;

  static Range any() { return {}; }
  static Range between(double lo, double hi) { return {lo, hi, false}; }
  static Range at_least(double lo) { return {lo, std::nullopt, false}; }
  static Range above(double lo) { return {lo, std::nullopt, true}; }
  static Range above_up_to(double lo, double hi) { return {lo, hi, true}; }
  static Range at_least_below(double lo, double hi) { return {lo, hi, false, true}; }

  bool contains(double v) const {
    if (min && (min_exclusive ? !(v > *min) : !(v >= *min))) return false;
    return !max || (max_exclusive ? v < *max : v <= *max);
  }
  // The schema's words for it (a whole bound as an integer: "minimum": 1, not 1.0).
  void describe(nlohmann::json& schema) const {
    if (min) schema[min_exclusive ? "exclusiveMinimum" : "minimum"] = bound(*min);
    if (max) schema[max_exclusive ? "exclusiveMaximum" : "maximum"] = bound(*max);
  }
  static nlohmann::json bound(double v) {
    return v == std::floor(v) && std::fabs(v) < 1e15 ? nlohmann::json(static_cast<long long>(v))
                                                     : nlohmann::json(v);
  }
  std::string text() const {
    auto n = [](double v) { return bound(v).dump(); };
    std::string t;
    if (min) t += (min_exclusive ? "> " : ">= ") + n(*min);
    if (max) t += (t.empty() ? "" : ", ") + std::string(max_exclusive ? "< " : "<= ") + n(*max);
    return t;
  }
};

template <class Config>
class Parameters {
 public:
  explicit Parameters(std::string component) : component_(std::move(component)) {}

  // `def` keeps its own JSON type in the schema (100 stays 100, 1.0 stays 1.0): a config block
  // completed with the defaults is hashed into stage keys, and 100 and 100.0 hash apart.
  template <class Default, class = std::enable_if_t<std::is_arithmetic_v<Default>>>
  Parameters& number(const char* key, double Config::*field, Default def, Range range,
                     const char* description) {
    nlohmann::json s = {{"type", "number"}, {"default", def}, {"description", description}};
    range.describe(s);
    return add(
        key, s,
        [component = component_, key = std::string(key), field, range](Config& c, const nlohmann::json& v) {
          if (!v.is_number()) fail(component, key, "must be a number, not " + v.dump());
          if (!range.contains(v.get<double>()))
            fail(component, key, "must be " + range.text() + ", not " + v.dump());
          c.*field = v.get<double>();
        });
  }

  template <class Int, class = std::enable_if_t<std::is_integral_v<Int> && !std::is_same_v<Int, bool>>>
  Parameters& integer(const char* key, Int Config::*field, Int def, Range range, const char* description) {
    nlohmann::json s = {{"type", "integer"}, {"default", def}, {"description", description}};
    range.describe(s);
    return add(
        key, s,
        [component = component_, key = std::string(key), field, range](Config& c, const nlohmann::json& v) {
          if (!v.is_number_integer()) fail(component, key, "must be an integer, not " + v.dump());
          if (!range.contains(v.get<double>()))
            fail(component, key, "must be " + range.text() + ", not " + v.dump());
          c.*field = v.get<Int>();
        });
  }

  // A number that may be left null (its default): the component then derives the value itself.
  Parameters& optional_number(const char* key, std::optional<double> Config::*field, Range range,
                              const char* description) {
    nlohmann::json s = {{"type", {"number", "null"}}, {"default", nullptr}, {"description", description}};
    range.describe(s);
    return add(
        key, s,
        [component = component_, key = std::string(key), field, range](Config& c, const nlohmann::json& v) {
          if (v.is_null()) {
            c.*field = std::nullopt;
            return;
          }
          if (!v.is_number()) fail(component, key, "must be a number or null, not " + v.dump());
          if (!range.contains(v.get<double>()))
            fail(component, key, "must be " + range.text() + ", not " + v.dump());
          c.*field = v.get<double>();
        });
  }

  Parameters& boolean(const char* key, bool Config::*field, bool def, const char* description) {
    nlohmann::json s = {{"type", "boolean"}, {"default", def}, {"description", description}};
    return add(key, s,
               [component = component_, key = std::string(key), field](Config& c, const nlohmann::json& v) {
                 if (!v.is_boolean()) fail(component, key, "must be true or false, not " + v.dump());
                 c.*field = v.get<bool>();
               });
  }

  Parameters& choice(const char* key, std::string Config::*field, const std::string& def,
                     std::vector<std::string> options, const char* description) {
    nlohmann::json s = {{"enum", options}, {"default", def}, {"description", description}};
    return add(
        key, s,
        [component = component_, key = std::string(key), field, options](Config& c, const nlohmann::json& v) {
          for (const auto& o : options)
            if (v.is_string() && v.get<std::string>() == o) {
              c.*field = o;
              return;
            }
          fail(component, key, "must be one of " + nlohmann::json(options).dump() + ", not " + v.dump());
        });
  }

  Parameters& text(const char* key, std::string Config::*field, const std::string& def,
                   const char* description) {
    nlohmann::json s = {{"type", "string"}, {"default", def}, {"description", description}};
    return add(key, s,
               [component = component_, key = std::string(key), field](Config& c, const nlohmann::json& v) {
                 if (!v.is_string()) fail(component, key, "must be a string, not " + v.dump());
                 c.*field = v.get<std::string>();
               });
  }

  // A nested component's block (`kind` as the host names it: "regulariser"): its name or an
  // object with "name" and its own keys, which the host resolves against that component's schema
  // before this one sees it.
  Parameters& component(const char* key, nlohmann::json Config::*field, const std::string& def,
                        const char* kind, const char* description) {
    nlohmann::json s = {{"x-priorlab-component", kind},
                        {"type", {"string", "object"}},
                        {"default", def},
                        {"description", description}};
    return add(key, s,
               [component = component_, key = std::string(key), field](Config& c, const nlohmann::json& v) {
                 if (!v.is_string() && !v.is_object())
                   fail(component, key, "must be a component's name or block, not " + v.dump());
                 c.*field = v;
               });
  }

  // A block of another schema's keys (default {}), which the component completes itself (for
  // example GAIL's generator, a PPO config).
  Parameters& block(const char* key, nlohmann::json Config::*field, const char* description) {
    nlohmann::json s = {
        {"type", "object"}, {"default", nlohmann::json::object()}, {"description", description}};
    return add(key, s,
               [component = component_, key = std::string(key), field](Config& c, const nlohmann::json& v) {
                 if (!v.is_object()) fail(component, key, "must be an object, not " + v.dump());
                 c.*field = v;
               });
  }

  // An annotation on the row declared last, for the host's readers of schemas, for example
  // ("x-priorlab-keyed-when-set", true); it changes no binding.
  Parameters& annotate(const char* name, nlohmann::json value) {
    if (rows_.empty()) fail(component_, name, "annotates no row");
    rows_.back().schema[name] = std::move(value);
    return *this;
  }

  // The JSON Schema (draft 7) of a config block with these keys and no others.
  nlohmann::json schema(const std::string& title, const std::string& description = "") const {
    nlohmann::json s = {{"$schema", "http://json-schema.org/draft-07/schema#"},
                        {"title", title},
                        {"type", "object"},
                        {"additionalProperties", false},
                        {"properties", nlohmann::json::object()}};
    if (!description.empty()) s["description"] = description;
    for (const auto& row : rows_) s["properties"][row.key] = row.schema;
    return s;
  }

  // `base` with every field at its row's default.
  Config defaults(Config base = Config()) const {
    for (const auto& row : rows_) row.set(base, row.schema["default"]);
    return base;
  }

  // `base` with every field read from `config` (an absent key: its default); a value its row
  // refuses, a key no row has, or a config that is not an object throws UserError.
  Config bind(const nlohmann::json& config, Config base = Config()) const {
    if (!config.is_null() && !config.is_object())
      fail(component_, "", "config must be an object, not " + config.dump());
    if (config.is_object())
      for (auto it = config.begin(); it != config.end(); ++it)
        if (!find(it.key())) fail(component_, it.key(), "is not a parameter");
    for (const auto& row : rows_) {
      const bool given = config.is_object() && config.contains(row.key);
      row.set(base, given ? config.at(row.key) : row.schema["default"]);
    }
    return base;
  }

  const std::string& component() const { return component_; }

 private:
  struct Row {
    std::string key;
    nlohmann::json schema;
    std::function<void(Config&, const nlohmann::json&)> set;
  };

  Parameters& add(const char* key, const nlohmann::json& schema,
                  std::function<void(Config&, const nlohmann::json&)> set) {
    if (find(key)) fail(component_, key, "is declared twice");
    Row row{key, schema, std::move(set)};
    Config probe{};
    row.set(probe, schema["default"]);  // a default its own row refuses is found at once
    rows_.push_back(std::move(row));
    return *this;
  }
  const Row* find(const std::string& key) const {
    for (const auto& row : rows_)
      if (row.key == key) return &row;
    return nullptr;
  }
  [[noreturn]] static void fail(const std::string& component, const std::string& key,
                                const std::string& reason) {
    throw UserError(component + ": " + (key.empty() ? reason : key + " " + reason));
  }

  std::string component_;
  std::vector<Row> rows_;
};

}  // namespace priorlab
