// The results site: the layout read, its numbers computed into results.json, the page rendered
// from it, both written.
#include "reporting/report_site.h"

#include <filesystem>

namespace priorlab {
namespace fs = std::filesystem;

std::string results_site_appendix() {
  return R"(## How this page is made

Runs live outside the checkout (a reproduction's folders hold checkpoints, replay and
demonstrations: hundreds of MB per run) and resume from their checkpoints; what they measured is
kept in git, in the results ledger `results/paper/` (docs/run_folder.md, "The results ledger"):

```
# from a fixed commit's build (a worktree outside the checkout), in the background:
nice priorlab run experiments/paper/main_roundabout.json --out /work/runs/paper   # one one-thread job per core
# as runs finish (any build): record them, commit the ledger
priorlab ledger add /work/runs/paper results/paper && git add results/paper
# regenerate this page
priorlab report results/paper --site docs/results
```

`plan` and `run` treat a run recorded in the ledger as done (the paper manifests name it), so a
new machine starts from the repository alone and runs only what is missing; the demonstrations
and priors it regenerates are checked against the SHA-256 the ledger recorded. The paper
manifests share one output folder and one ledger: SAC and PPO, which do not depend on the
demonstrator, are one run for both left turns and appear in both columns; BC is one policy per
task. What was found out about why a result differs from the paper's is written by hand in
`results/paper/notes.md`, which the page shows after the claims.
)";
}

json write_results_site(const std::vector<RunRecord>& records, const json& paper,
                        const SiteOptions& options) {
  auto [doc, origin] = options.layout.is_null() ? load_site_layout(options.layout_file)
                                                : std::make_pair(options.layout, options.layout_origin);
  const SiteLayout layout = parse_site_layout(doc, origin);
  json results = compute_results_site(records, layout, paper, options);
  results["layout"] = doc;
  const std::string page = render_results_site(results);
  write_text_file((fs::path(options.dir) / "README.md").string(), page);
  write_json_file((fs::path(options.dir) / "results.json").string(), results);
  return results;
}

}  // namespace priorlab
