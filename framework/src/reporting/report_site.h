// The results site (docs/results/): README.md with a layout's tables (paper protocol and robust
// numbers with the paper's beside them), figures, sample efficiency against a baseline,
// probability of improvement and IQM, the claims, the training diagnostics, and results.json
// with every number; written from a ledger by `priorlab report --site`. The layout (which tables,
// rows, figures and claims) is data: the paper's is experiments/paper/site.layout.json
// (reporting/site_layout.h). The numbers are computed once into results.json (site_compute.cpp)
// and the page is rendered from results.json alone (site_render.cpp).
#pragma once

#include <string>
#include <vector>

#include "reporting/report.h"
#include "reporting/site_layout.h"

namespace priorlab {

struct SiteOptions {
  // The layout: `layout` when it is not null (named `layout_origin` in messages), else the file
  // load_site_layout finds (`layout_file`, else the paper's).
  json layout;
  std::string layout_origin = "layout";
  std::string layout_file;
  std::string dir;                             // output folder (docs/results)
  std::string command;                         // the command that generated it, printed at the top
  std::string appendix;                        // markdown appended at the end (how the ledger is filled)
  std::vector<std::string> stage_record_dirs;  // LEDGER/stages folders, for their CPU time
  // LEDGER/notes.md files: what was found out about why the runs and the paper differ, written
  // by hand and kept with the ledger; the page shows them after the claims.
  std::vector<std::string> notes_files;
  // LEDGER/priors/TASK.json: tools/probe_priors' probes of each task's priors ("What the priors are").
  std::vector<std::string> probe_files;
  double smooth_steps = 3000;
  int resamples = 2000;
};

// The closing section of the page: how the ledger is filled and the page regenerated.
std::string results_site_appendix();

// results.json's content, less its "layout" (write_results_site adds the layout's document); draws
// the figures into options.dir/figures.
json compute_results_site(const std::vector<RunRecord>& runs, const SiteLayout& layout, const json& paper,
                          const SiteOptions& options);
// README.md from results.json alone.
std::string render_results_site(const json& results);
// Both, writing options.dir/README.md and results.json; returns results.json's content.
json write_results_site(const std::vector<RunRecord>& runs, const json& paper, const SiteOptions& options);

}  // namespace priorlab
