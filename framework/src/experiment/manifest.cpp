#include "experiment/manifest.h"

#include <filesystem>
#include <set>

namespace priorlab {
namespace fs = std::filesystem;

namespace {

json load_with_extends(const std::string& file, std::set<std::string>& seen,
                       std::vector<ManifestProblem>* problems, const std::string& top) {
  std::error_code ec;
  std::string canonical = fs::weakly_canonical(file, ec).string();
  if (seen.count(canonical)) {
    problems->push_back({top, "/extends", "'" + file + "' extends itself (a cycle)"});
    return json::object();
  }
  seen.insert(canonical);
  json doc = read_json_file(file);
  if (!doc.is_object()) {
    problems->push_back({file, "", "a manifest is a JSON object"});
    return json::object();
  }
  auto ext = doc.find("extends");
  if (ext == doc.end()) return doc;
  if (!ext->is_string()) {
    problems->push_back({file, "/extends", "expected a file name (string)"});
    return doc;
  }
  fs::path base = fs::path(file).parent_path() / ext->get<std::string>();
  if (!fs::exists(base)) {
    problems->push_back({file, "/extends", "no such file '" + base.string() + "'"});
    return doc;
  }
  json merged = load_with_extends(base.string(), seen, problems, top);
  // Relative paths of the base stay relative to the base: make them absolute first.
  if (merged.contains("plugin_paths") && merged["plugin_paths"].is_array()) {
    for (auto& p : merged["plugin_paths"])
      if (p.is_string() && fs::path(p.get<std::string>()).is_relative())
        p = (fs::absolute(base.parent_path()) / p.get<std::string>()).lexically_normal().string();
  }
  json own = doc;
  own.erase("extends");
  deep_merge(merged, own);
  return merged;
}

std::string block_name(const json& block) {
  if (block.is_string()) return block.get<std::string>();
  if (block.is_object() && block.contains("name") && block["name"].is_string())
    return block["name"].get<std::string>();
  return "";
}

void resolve_block(PluginRegistry& registry, ComponentKind kind, json& doc, const std::string& dotted,
                   const std::string& file, const std::string& run_note,
                   std::vector<ManifestProblem>* problems) {
  json* block = const_cast<json*>(find_dotted(doc, dotted));
  if (!block) return;
  std::vector<SchemaError> errors;
  ResolvedBlock resolved = registry.resolve(kind, *block, &errors);
  for (const auto& e : errors)
    problems->push_back({file, dotted_to_pointer(dotted) + e.pointer, e.message + run_note});
  if (errors.empty()) *block = resolved.as_block();
}

// The prior block's "seed" is the host's (the manifest schema's; stage.h, prior_fit_seed): the
// rest goes through the plugin's schema, and the seed is kept beside it, 0 when not given. The
// resolved block is the one it was when the plugins declared the key themselves, so stage keys
// stay as they were.
void resolve_prior_block(PluginRegistry& registry, json& doc, const std::string& file,
                         const std::string& run_note, std::vector<ManifestProblem>* problems) {
  json* block = const_cast<json*>(find_dotted(doc, "prior"));
  if (!block) return;
  json seed = 0;
  if (block->is_object() && block->contains("seed")) {
    seed = (*block)["seed"];
    block->erase("seed");
  }
  const std::size_t before = problems->size();
  resolve_block(registry, ComponentKind::prior, doc, "prior", file, run_note, problems);
  if (problems->size() == before && block->is_object()) (*block)["seed"] = seed;
}

}  // namespace

std::vector<json> expand_sweep(const json& sweep) {
  std::vector<json> sets{json::object()};
  if (sweep.contains("grid")) {
    for (auto it = sweep["grid"].begin(); it != sweep["grid"].end(); ++it) {
      std::vector<json> next;
      for (const auto& partial : sets)
        for (const auto& value : it.value()) {
          json s = partial;
          s[it.key()] = value;
          next.push_back(s);
        }
      sets = next;
    }
  }
  if (sweep.contains("list") && !sweep["list"].empty()) {
    std::vector<json> next;
    for (const auto& partial : sets)
      for (const auto& entry : sweep["list"]) {
        json s = partial;
        for (auto it = entry.begin(); it != entry.end(); ++it) s[it.key()] = it.value();
        next.push_back(s);
      }
    sets = next;
  }
  return sets;
}

std::string overrides_label(const json& overrides) {
  std::string label;
  for (auto it = overrides.begin(); it != overrides.end(); ++it) {
    std::string value = it.value().is_string() ? it.value().get<std::string>() : it.value().dump();
    if (it.value().is_object() && it.value().contains("name") && it.value()["name"].is_string())
      value = it.value()["name"].get<std::string>();
    label += (label.empty() ? "" : ",") + it.key() + "=" + value;
  }
  return label;
}

namespace {

// What the agent needs decides which stages the run has: no prior fitted for SAC, PPO or GAIL,
// no demonstrations collected for SAC or PPO (the paper did neither). A need without its block
// is a problem; returns the needs.
ComponentNeeds check_needs(const PluginRegistry& registry, const json& config, const std::string& file,
                           const std::string& note, std::vector<ManifestProblem>* problems) {
  ComponentNeeds needs = registry.needs(ComponentKind::agent, config["train"]["agent"]);
  std::string agent_name = block_name(config["train"]["agent"]);
  if (needs.prior && !config.contains("prior"))
    problems->push_back(
        {file, "/prior", "agent '" + agent_name + "' needs an expert prior: add a \"prior\" block" + note});
  if (needs.demos && !config.contains("demos"))
    problems->push_back(
        {file, "/demos", "agent '" + agent_name + "' needs demonstrations: add a \"demos\" block" + note});
  return needs;
}

// Report labels: defaults derived from the components unless the manifest names them.
void default_labels(const PluginRegistry& registry, json& config) {
  if (!config.contains("method")) {
    // The agent's name, or the name of the component it is assembled with (a nested block
    // its schema declares, as actor_critic's regulariser): the host reads no agent's keys.
    const json& agent = config["train"]["agent"];
    std::string method = block_name(agent);
    for (const auto& nested : registry.nested_components(ComponentKind::agent, method)) {
      if (agent.is_object() && agent.contains(nested.first) && !block_name(agent[nested.first]).empty()) {
        method = block_name(agent[nested.first]);
        break;
      }
    }
    config["method"] = method;
  }
  if (!config.contains("task")) {
    // The paper's task names are the demonstrators' (left_turn_aggressive, roundabout).
    std::string task = block_name(config["env"]);
    if (config.contains("demos") && config["demos"].contains("demonstrator"))
      task = block_name(config["demos"]["demonstrator"]);
    config["task"] = task;
  }
}

// --set path=value overrides, applied to the document before it is validated.
void apply_sets(json& document, const std::vector<std::string>& sets, const std::string& file,
                std::vector<ManifestProblem>* problems) {
  for (const auto& set : sets) {
    auto eq = set.find('=');
    if (eq == std::string::npos || eq == 0) {
      problems->push_back({file, "", "--set '" + set + "': expected path=value"});
      continue;
    }
    try {
      set_dotted(document, set.substr(0, eq), parse_cli_value(set.substr(eq + 1)));
    } catch (const UserError& e) {
      problems->push_back({file, dotted_to_pointer(set.substr(0, eq)), std::string("--set: ") + e.what()});
    }
  }
}

// The plugin folders the manifest names (relative to it), loaded into the registry.
void load_plugin_paths(const json& doc, Manifest& m, PluginRegistry& registry,
                       std::vector<ManifestProblem>* problems) {
  for (const auto& p : doc.value("plugin_paths", json::array())) {
    fs::path path = p.get<std::string>();
    if (path.is_relative()) path = fs::path(m.directory) / path;
    m.plugin_paths.push_back(path.lexically_normal().string());
  }
  if (m.plugin_paths.empty()) return;
  std::size_t known = registry.errors().size();
  registry.load_directories(m.plugin_paths);
  for (std::size_t i = known; i < registry.errors().size(); ++i)
    problems->push_back({m.file, "/plugin_paths", registry.errors()[i]});
}

// One run's complete config: the base with the run's overrides applied and validated, each
// block resolved against its component, the stages its agent needs kept and its labels set.
// false (with the problems) when the run cannot be had.
bool complete_run(const json& base, const Schema& schema, PluginRegistry& registry, const Manifest& m,
                  RunSpec& run, std::vector<ManifestProblem>* problems) {
  const std::string& file = m.file;
  std::string note = run.label.empty() ? "" : " (in run " + run.label + ")";
  json config = base;
  bool ok = true;
  for (auto it = run.overrides.begin(); it != run.overrides.end(); ++it) {
    try {
      set_dotted(config, it.key(), it.value());
    } catch (const UserError& e) {
      problems->push_back({file, "/sweep", e.what()});
      ok = false;
    }
  }
  if (!ok) return false;
  auto errors = schema.validate(config);
  for (const auto& e : errors) problems->push_back({file, e.pointer, e.message + note});
  if (!errors.empty()) return false;
  config = schema.with_defaults(config);
  resolve_block(registry, ComponentKind::environment, config, "env", file, note, problems);
  resolve_block(registry, ComponentKind::demonstrator, config, "demos.demonstrator", file, note, problems);
  resolve_prior_block(registry, config, file, note, problems);
  resolve_block(registry, ComponentKind::agent, config, "train.agent", file, note, problems);
  if (config.contains("prior") && !config.contains("demos"))
    problems->push_back(
        {file, "/prior", "a prior is fitted on demonstrations: add a \"demos\" block" + note});
  const ComponentNeeds needs = check_needs(registry, config, file, note, problems);
  run.seeded = needs.seeded;
  if (config.contains("demos") && config["demos"].contains("file")) {
    fs::path demo_file = config["demos"]["file"].get<std::string>();
    if (demo_file.is_relative()) demo_file = fs::path(m.directory) / demo_file;
    config["demos"]["file"] = demo_file.lexically_normal().string();
  }
  default_labels(registry, config);
  if (!needs.prior) config.erase("prior");
  if (!needs.demos) config.erase("demos");
  config.erase("extends");
  config.erase("$schema");
  run.config = config;
  return true;
}

}  // namespace

Manifest load_manifest(const std::string& file, const std::vector<std::string>& sets,
                       PluginRegistry& registry, std::vector<ManifestProblem>* problems) {
  Manifest m;
  m.file = file;
  m.directory = fs::absolute(fs::path(file)).parent_path().string();
  std::size_t before = problems->size();
  std::set<std::string> seen;
  try {
    m.document = load_with_extends(file, seen, problems, file);
  } catch (const UserError& e) {
    std::string what = e.what();
    // read_json_file's message is "FILE: reason"; keep it on the manifest's line format.
    auto colon = what.find(": ");
    problems->push_back(
        {what.substr(0, colon), "", colon == std::string::npos ? what : what.substr(colon + 2)});
    return m;
  }
  apply_sets(m.document, sets, file, problems);
  if (problems->size() > before) return m;

  static const Schema manifest_schema = Schema::parse(manifest_schema_text(), "manifest schema");
  for (const auto& e : manifest_schema.validate(m.document))
    problems->push_back({file, e.pointer, e.message});
  if (problems->size() > before) return m;
  json doc = manifest_schema.with_defaults(m.document);
  load_plugin_paths(doc, m, registry, problems);

  // Sweep paths must name something the manifest can hold: apply each set and re-validate.
  std::vector<json> override_sets = expand_sweep(doc.value("sweep", json::object()));
  json base = doc;
  base.erase("sweep");
  std::set<std::string> labels;
  for (std::size_t i = 0; i < override_sets.size(); ++i) {
    RunSpec run;
    run.index = static_cast<int>(i);
    run.overrides = override_sets[i];
    run.label = overrides_label(run.overrides);
    if (!complete_run(base, manifest_schema, registry, m, run, problems)) continue;
    if (!labels.insert(run.label).second) {
      problems->push_back({file, "/sweep", "two runs have the same overrides '" + run.label + "'"});
      continue;
    }
    m.runs.push_back(run);
  }
  if (problems->size() > before) m.runs.clear();
  return m;
}

}  // namespace priorlab
