// A results site's layout: which tasks, tables, rows, figures and claims it shows, and in which
// colours. The paper's is data (experiments/paper/site.layout.json, installed as share/priorlab/
// paper_site.json), checked against schemas/site_layout.schema.json; the host knows no method,
// task or table of the paper by name.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "core/json_util.h"

namespace priorlab {

struct SiteLayout {
  struct Task {
    std::string key, title;
  };
  struct Row {
    std::string key, name;
    // Another row's runs (the main table's row runs_of_row), named runs_of_method in the curves;
    // empty: the row's own runs (a run's report.paper_row).
    std::string runs_of_row, runs_of_method;
  };
  struct Table {
    std::string key, title, short_name;
    std::string figure_title, figure_file;  // the learning curves; empty: none
    std::vector<Row> rows;
    std::string durations_key, durations_title;  // a duration table beside it; empty: none
    bool ablation = false;                       // the rows are an ablation in order
    std::string row_label_suffix;                // " demonstrations": how a claim names a row
  };
  struct Panel {
    std::string letter, method, task, caption;
  };
  struct SuccessClaim {
    std::string a, b;
    bool or_equal = false;
    std::vector<std::string> tasks;  // empty: every task
  };
  struct LongerClaim {
    std::string a, a_task, b, b_task;
  };
  struct LongerByClaim {
    std::vector<std::string> methods;
    std::string task, against;
    double low_s = 0, high_s = 0;
  };
  struct PriorRule {
    std::string key, colour;
  };

  std::string title = "Results";
  std::vector<Task> tasks;
  std::map<std::string, std::string> colours;
  std::vector<Table> tables;
  std::string main_table;
  std::vector<PriorRule> prior_rules;
  std::string prior_probes_text;
  std::string dynamics_title, dynamics_prefix = "dynamics";
  std::vector<Panel> dynamics;
  std::vector<std::string> ours, baselines;
  std::string efficiency_baseline, efficiency_paper, efficiency_claim_note;  // no baseline: no section
  std::vector<SuccessClaim> success_claims;
  std::vector<LongerClaim> longer_claims;
  std::vector<LongerByClaim> longer_by_claims;
  std::vector<std::string> expert_time_methods;
  double expert_time_tolerance = 0;
  std::string collision_baseline;
  std::vector<std::string> collision_methods, collision_tasks;
  std::string ablation_hard, ablation_easy;  // empty: no "gap grows with difficulty" claim
  std::string claims_history;

  // A task's column title, or the key itself when the layout has no such task.
  std::string task_title(const std::string& key) const;
  const Table* table(const std::string& key) const;
  const Table& main() const { return *table(main_table); }
  bool has_claims() const;
};

// Checks `doc` against the layout schema and its cross-references (every task, table and row a
// claim or panel names exists), throwing UserError "ORIGIN: /json/pointer: reason".
SiteLayout parse_site_layout(const json& doc, const std::string& origin);
// `--layout FILE`, else PRIORLAB_SITE_LAYOUT, else the paper's (share/priorlab/paper_site.json
// beside the executable or in the build tree); returns the document and where it came from.
std::pair<json, std::string> load_site_layout(const std::string& explicit_file);

}  // namespace priorlab
