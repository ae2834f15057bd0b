// A component's config as the host hands it to the component's constructor: completed with the
// component's schema defaults (components read their validated config and keep no defaults of
// their own). For tests that construct a component class directly to reach its internals.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "priorlab/schema_defaults.h"

namespace priorlab::testkit {

// T::schema() returns the component's JSON Schema text.
template <class T>
nlohmann::json configured(nlohmann::json config = nlohmann::json::object()) {
  return priorlab::with_schema_defaults(std::string(T::schema()), std::move(config));
}

}  // namespace priorlab::testkit
