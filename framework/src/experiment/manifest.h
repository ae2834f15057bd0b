// Experiment manifests: loading (extends, --set overrides), validation against the manifest
// schema and each component's own schema, and sweep expansion into runs.
#pragma once

#include <string>
#include <vector>

#include "core/json_util.h"
#include "core/plugin_registry.h"
#include "execution/process.h"

namespace priorlab {

struct ManifestProblem {
  std::string file;
  std::string pointer;
  std::string message;
  // One line, whatever the manifest's strings quoted in it hold.
  std::string line() const { return one_line(file + ":" + pointer + ": " + message, 100000); }
};

// One point of the sweep: a fully resolved configuration.
struct RunSpec {
  int index = 0;
  std::string label;                // "seed=0,train.agent.regulariser=value_penalty" ("" without a sweep)
  json overrides = json::object();  // dotted path -> value
  json config;                      // resolved: defaults filled, component blocks completed, labels set
  // False when no component of the run draws random numbers: its seed then changes nothing, and
  // runs that differ only in it share one train stage.
  bool seeded = true;
};

struct Manifest {
  std::string file;                       // as given
  std::string directory;                  // for relative paths inside it
  json document;                          // after extends and --set, before sweep expansion
  std::vector<std::string> plugin_paths;  // absolute
  std::vector<RunSpec> runs;
};

// The manifest schema shipped with the host (schemas/manifest.schema.json, embedded).
const std::string& manifest_schema_text();

// Reads the manifest, follows "extends", applies --set overrides and validates the document.
// Problems go to `problems`; when there are any, the returned manifest has no runs.
// Plugin folders named by the manifest are loaded into `registry` before component checks.
Manifest load_manifest(const std::string& file, const std::vector<std::string>& sets,
                       PluginRegistry& registry, std::vector<ManifestProblem>* problems);

// Expands a sweep block into override sets (grid product, then times each list entry).
std::vector<json> expand_sweep(const json& sweep);

// "seed=0,train.agent.lr=0.001": the label of an override set, stable across runs.
std::string overrides_label(const json& overrides);

}  // namespace priorlab
