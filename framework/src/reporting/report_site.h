// The results site (docs/results/): README.md with Tables 2-5 in the paper's layout (paper
// protocol and robust numbers with the paper's beside them), Figs. 4-7, the sample-efficiency
// fraction against SAC, probability of improvement and IQM, the training diagnostics, and
// results.json with every number; written from a ledger by `priorlab report --site`.
#pragma once

#include <string>
#include <vector>

#include "reporting/report.h"

namespace priorlab {

struct SiteOptions {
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

// Returns results.json's content.
json write_results_site(const std::vector<RunRecord>& runs, const json& paper, const SiteOptions& options);

}  // namespace priorlab
