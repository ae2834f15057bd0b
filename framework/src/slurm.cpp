// The Slurm backend: one job array per stage kind (demos, prior, train, eval), each depending on
// the previous array (afterok, with --kill-on-invalid-dep so a failed input cancels its
// readers). Every array task runs `priorlab _stage --spec FILE`, exactly as the local runner.
#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "records.h"
#include "runner.h"
#include "stage.h"

namespace priorlab {
namespace fs = std::filesystem;

namespace {
std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\'') out += "'\\''";
    else out += c;
  }
  return out + "'";
}

}  // namespace

int submit_slurm(Plan& plan, const Manifest& manifest, const RunOptions& options) {
  fs::path root = fs::path(plan.out_dir) / "slurm";
  fs::create_directories(root / "logs");
  write_plan(plan);
  const int threads = threads_per_job(manifest.runs.empty() ? 0 : manifest.runs[0].config.value("threads", 0),
                                      1, options.cores > 0 ? options.cores : 1);
  const char* sbatch_env = std::getenv("PRIORLAB_SBATCH");
  std::string sbatch = sbatch_env ? sbatch_env : "sbatch";
  std::string previous_job;
  json submitted = json::array();
  for (StageKind kind : {StageKind::demos, StageKind::prior, StageKind::train, StageKind::eval}) {
    std::vector<int> todo;
    for (std::size_t i = 0; i < plan.stages.size(); ++i)
      if (plan.stages[i].kind == kind && plan.stages[i].state != StageState::cached)
        todo.push_back(static_cast<int>(i));
    if (todo.empty()) continue;
    std::string script = "#!/bin/bash\n";
    script += "#SBATCH --job-name=priorlab-" + manifest.document.value("name", std::string("x")) + "-" + to_string(kind) + "\n";
    script += "#SBATCH --array=0-" + std::to_string(todo.size() - 1) + "%" + std::to_string(std::max(1, options.jobs)) + "\n";
    script += "#SBATCH --cpus-per-task=" + std::to_string(threads) + "\n";
    script += "#SBATCH --output=" + (root / "logs").string() + "/" + to_string(kind) + "-%a.out\n";
    script += "export OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=" + std::to_string(threads) + "\n";
    script += "specs=(\n";
    for (int i : todo) {
      const Stage& s = plan.stages[i];
      fs::create_directories(s.dir);
      std::string spec_file = (fs::path(s.dir) / (std::string("stage-") + to_string(kind) + ".json")).string();
      write_json_file(spec_file, stage_spec(plan, manifest, i, threads));
      script += "  " + shell_quote(spec_file) + "\n";
    }
    script += ")\n";
    script += "spec=\"${specs[$SLURM_ARRAY_TASK_ID]}\"\n";
    script += "dir=$(dirname \"$spec\")\n";
    script += "exec " + shell_quote(options.executable) + " _stage --spec \"$spec\" >>\"$dir/log.txt\" 2>&1\n";
    fs::path script_file = root / (std::string(to_string(kind)) + ".sbatch");
    write_text_file(script_file.string(), script);
    std::string command = sbatch + " --parsable";
    if (!previous_job.empty()) command += " --dependency=afterok:" + previous_job + " --kill-on-invalid-dep=yes";
    command += " " + shell_quote(script_file.string()) + " 2>&1";
    int code = 0;
    std::string out = run_command(command, &code);
    if (code != 0) {
      std::fprintf(stderr, "priorlab: sbatch failed for %s: %s\n", script_file.c_str(), out.c_str());
      return 1;
    }
    std::string job = out.substr(0, out.find(';'));
    previous_job = job;
    submitted.push_back({{"kind", to_string(kind)}, {"job", job}, {"tasks", todo.size()},
                         {"script", script_file.string()}});
    std::printf("submitted %s: job %s (%zu task(s))\n", to_string(kind), job.c_str(), todo.size());
  }
  write_json_file((root / "jobs.json").string(), submitted);
  if (submitted.empty()) std::printf("nothing to submit: every stage is cached\n");
  return 0;
}

}  // namespace priorlab
