#include "reporting/site_layout.h"

#include <cstdlib>
#include <filesystem>
#include <set>

#include "core/schema.h"
#include "reporting/report.h"

namespace priorlab {

const std::string& site_layout_schema_text();  // compiled in from schemas/site_layout.schema.json

namespace fs = std::filesystem;

std::string SiteLayout::task_title(const std::string& key) const {
  for (const auto& t : tasks)
    if (t.key == key) return t.title;
  return key;
}

const SiteLayout::Table* SiteLayout::table(const std::string& key) const {
  for (const auto& t : tables)
    if (t.key == key) return &t;
  return nullptr;
}

bool SiteLayout::has_claims() const {
  bool ablations = false;
  for (const auto& t : tables) ablations = ablations || t.ablation;
  return !success_claims.empty() || !longer_claims.empty() || !longer_by_claims.empty() ||
         !expert_time_methods.empty() || !collision_methods.empty() || ablations ||
         !efficiency_baseline.empty();
}

namespace {

std::vector<std::string> strings(const json& j, const char* key) {
  return j.contains(key) ? j[key].get<std::vector<std::string>>() : std::vector<std::string>{};
}

std::string text(const json& j, const char* key) { return j.value(key, std::string()); }

SiteLayout::Table table_of(const json& t) {
  SiteLayout::Table table;
  table.key = t["key"];
  table.title = t["title"];
  table.short_name = t.value("short", table.title.substr(0, table.title.find(':')));
  if (t.contains("figure")) {
    table.figure_title = t["figure"]["title"];
    table.figure_file = t["figure"]["file"];
  }
  for (const auto& r : t["rows"]) {
    const json of = r.value("runs_of", json::object());
    table.rows.push_back(
        {r["key"], r["name"], of.value("row", std::string()), of.value("method", std::string())});
  }
  if (t.contains("durations")) {
    table.durations_key = t["durations"]["key"];
    table.durations_title = t["durations"]["title"];
  }
  table.ablation = t.contains("ablation");
  if (table.ablation) table.row_label_suffix = t["ablation"].value("row_label_suffix", std::string());
  return table;
}

void read_claims(SiteLayout& L, const json& c) {
  for (const auto& s : c.value("success", json::array()))
    L.success_claims.push_back({s["a"], s["b"], s.value("or_equal", false), strings(s, "tasks")});
  for (const auto& s : c.value("longer", json::array())) {
    const std::string task = s["task"];
    L.longer_claims.push_back(
        {s["a"], task, s.value("b", s["a"].get<std::string>()), s.value("b_task", task)});
  }
  for (const auto& s : c.value("longer_by", json::array()))
    L.longer_by_claims.push_back({strings(s, "methods"), s["task"], s["against"], s["low_s"], s["high_s"]});
  if (c.contains("expert_time")) {
    L.expert_time_methods = strings(c["expert_time"], "methods");
    L.expert_time_tolerance = c["expert_time"]["tolerance"];
  }
  if (c.contains("collisions")) {
    L.collision_baseline = c["collisions"]["baseline"];
    L.collision_methods = strings(c["collisions"], "methods");
    L.collision_tasks = strings(c["collisions"], "tasks");
  }
  if (c.contains("ablation_gap")) {
    L.ablation_hard = c["ablation_gap"]["hard"];
    L.ablation_easy = c["ablation_gap"]["easy"];
  }
  L.claims_history = text(c, "history");
}

// What the schema cannot say: names that must be the layout's own tasks, tables and rows.
class References {
 public:
  References(const SiteLayout& L, const json& doc, std::string origin)
      : doc_(doc), origin_(std::move(origin)) {
    for (const auto& t : L.tasks) tasks_.insert(t.key);
    for (const auto& r : L.main().rows) methods_.insert(r.key);
  }
  void task(const std::string& pointer) const { check(pointer, tasks_, "task"); }
  void method(const std::string& pointer) const { check(pointer, methods_, "row of the main table"); }
  void tasks(const std::string& pointer) const { each(pointer, &References::task); }
  void methods(const std::string& pointer) const { each(pointer, &References::method); }

 private:
  void check(const std::string& pointer, const std::set<std::string>& known, const char* what) const {
    const json::json_pointer p(pointer);
    if (!doc_.contains(p)) return;  // an optional key left out
    const std::string name = doc_.at(p).get<std::string>();
    if (!known.count(name))
      throw UserError(origin_ + ": " + pointer + ": \"" + name + "\" is not a " + what + " of the layout");
  }
  void each(const std::string& pointer, void (References::*one)(const std::string&) const) const {
    const json::json_pointer p(pointer);
    if (!doc_.contains(p)) return;
    for (std::size_t i = 0; i < doc_.at(p).size(); ++i) (this->*one)(pointer + "/" + std::to_string(i));
  }
  const json& doc_;
  std::string origin_;
  std::set<std::string> tasks_, methods_;
};

void check_references(const SiteLayout& L, const json& doc, const std::string& origin) {
  References refs(L, doc, origin);
  const json claims = doc.value("claims", json::object());
  refs.methods("/ours");
  refs.methods("/baselines");
  refs.method("/sample_efficiency/baseline");
  for (std::size_t i = 0; i < L.dynamics.size(); ++i) {
    refs.method("/dynamics/panels/" + std::to_string(i) + "/method");
    refs.task("/dynamics/panels/" + std::to_string(i) + "/task");
  }
  auto each = [&](const char* kind, auto&& one) {
    for (std::size_t i = 0; i < claims.value(kind, json::array()).size(); ++i)
      one("/claims/" + std::string(kind) + "/" + std::to_string(i));
  };
  each("success", [&](const std::string& p) {
    refs.method(p + "/a");
    refs.method(p + "/b");
    refs.tasks(p + "/tasks");
  });
  each("longer", [&](const std::string& p) {
    refs.method(p + "/a");
    refs.method(p + "/b");
    refs.task(p + "/task");
    refs.task(p + "/b_task");
  });
  each("longer_by", [&](const std::string& p) {
    refs.methods(p + "/methods");
    refs.task(p + "/task");
    refs.task(p + "/against");
  });
  refs.methods("/claims/expert_time/methods");
  refs.method("/claims/collisions/baseline");
  refs.methods("/claims/collisions/methods");
  refs.tasks("/claims/collisions/tasks");
  for (std::size_t t = 0; t < L.tables.size(); ++t)
    for (std::size_t r = 0; r < L.tables[t].rows.size(); ++r)
      refs.method("/tables/" + std::to_string(t) + "/rows/" + std::to_string(r) + "/runs_of/row");
  refs.task("/claims/ablation_gap/hard");
  refs.task("/claims/ablation_gap/easy");
}

}  // namespace

SiteLayout parse_site_layout(const json& doc, const std::string& origin) {
  static const Schema schema = Schema::parse(site_layout_schema_text(), "schemas/site_layout.schema.json");
  const auto errors = schema.validate(doc);
  if (!errors.empty())
    throw UserError(origin + ": " + (errors[0].pointer.empty() ? "/" : errors[0].pointer) + ": " +
                    errors[0].message);
  SiteLayout L;
  L.title = doc.value("title", L.title);
  for (const auto& t : doc["tasks"]) L.tasks.push_back({t["key"], t["title"]});
  if (doc.contains("colours")) L.colours = doc["colours"].get<std::map<std::string, std::string>>();
  for (const auto& t : doc["tables"]) L.tables.push_back(table_of(t));
  L.main_table = doc.value("main_table", L.tables.front().key);
  if (!L.table(L.main_table))
    throw UserError(origin + ": /main_table: \"" + L.main_table + "\" is not a table of the layout");
  const json probes = doc.value("prior_probes", json::object());
  for (const auto& r : probes.value("rules", json::array())) L.prior_rules.push_back({r["key"], r["colour"]});
  L.prior_probes_text = text(probes, "text");
  if (doc.contains("dynamics")) {
    L.dynamics_title = doc["dynamics"]["title"];
    L.dynamics_prefix = doc["dynamics"].value("file_prefix", L.dynamics_prefix);
    for (const auto& p : doc["dynamics"]["panels"])
      L.dynamics.push_back({p["letter"], p["method"], p["task"], p["caption"]});
  }
  L.ours = strings(doc, "ours");
  L.baselines = strings(doc, "baselines");
  if (doc.contains("sample_efficiency")) {
    L.efficiency_baseline = doc["sample_efficiency"]["baseline"];
    L.efficiency_paper = text(doc["sample_efficiency"], "paper");
    L.efficiency_claim_note = text(doc["sample_efficiency"], "claim_note");
  }
  read_claims(L, doc.value("claims", json::object()));
  check_references(L, doc, origin);
  return L;
}

std::pair<json, std::string> load_site_layout(const std::string& explicit_file) {
  if (!explicit_file.empty()) return {read_json_file(explicit_file), explicit_file};
  const std::string file = find_share_file("paper_site.json", "PRIORLAB_SITE_LAYOUT");
  if (file.empty())
    throw UserError(
        "no results-site layout: pass --layout FILE (experiments/paper/site.layout.json is the paper's) or "
        "set "
        "PRIORLAB_SITE_LAYOUT");
  return {read_json_file(file), file};
}

}  // namespace priorlab
