// The Slurm backend: one job per stage, depending (afterok, --kill-on-invalid-dep) on the jobs of
// exactly the stages it reads, so a failed stage cancels only what needs its output and every
// other run goes on. Each job runs `priorlab _stage --spec FILE`, exactly as the local runner.
// Train jobs are requeueable: Slurm signals the batch script (USR1) signal_grace_s before the
// time limit, the script passes SIGTERM on to the stage (which finishes its episode, checkpoints
// and exits 130) and requeues the job, which resumes from that checkpoint; pre-emption's SIGTERM
// takes the same path. sbatch settings come from the manifest's "slurm" block (every stage, then
// per stage kind) and `--sbatch ARG` (docs/slurm.md).
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <regex>
#include <set>
#include <sstream>

#include "execution/process.h"
#include "execution/runner.h"
#include "records/records.h"
#include "stages/stage.h"

namespace priorlab {
namespace fs = std::filesystem;

namespace {
std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\'')
      out += "'\\''";
    else
      out += c;
  }
  return out + "'";
}

bool has_control_character(const std::string& s) {
  for (char c : s)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) return true;
  return false;
}

// A value bound for an #SBATCH line. The batch script is a shell script: a line break in a value
// would end its #SBATCH line and start a command, so every value is one line without control
// characters; a named setting (partition, time, ...) is one word, not further options; an extra
// entry is an option. The manifest schema says the same; this is the check at the script, for
// what reaches it by other ways. Empty when the value is fine.
std::string sbatch_value_problem(const std::string& value, bool option) {
  if (has_control_character(value))
    return "has a control character (a line break would start a command in the batch script)";
  if (!option && value.find(' ') != std::string::npos)
    return "has a blank (one value; further sbatch options go in \"extra\")";
  if (option && value.rfind("--", 0) != 0) return "is not an sbatch option (it must start with --)";
  return {};
}

// Every string of a slurm block (and of its per-kind blocks) checked; throws a one-line UserError
// naming the manifest and the JSON pointer.
void check_sbatch_settings(const json& settings, const std::string& pointer, const std::string& file) {
  auto refuse = [&](const std::string& at, const std::string& problem, const json& value) {
    throw UserError(file + ":" + at + ": " + problem + ": " +
                    one_line(value.dump(-1, ' ', false, json::error_handler_t::replace), 80));
  };
  for (auto it = settings.begin(); it != settings.end(); ++it) {
    const std::string at = pointer + "/" + it.key();
    if (it.key() == "extra" && it.value().is_array()) {
      for (std::size_t i = 0; i < it.value().size(); ++i) {
        const json& e = it.value()[i];
        const std::string problem =
            e.is_string() ? sbatch_value_problem(e.get<std::string>(), true) : "is not a string";
        if (!problem.empty()) refuse(at + "/" + std::to_string(i), problem, e);
      }
    } else if (it.value().is_object()) {
      check_sbatch_settings(it.value(), at, file);
    } else if (it.value().is_string()) {
      const std::string problem = sbatch_value_problem(it.value().get<std::string>(), false);
      if (!problem.empty()) refuse(at, problem, it.value());
    }
  }
}

// What sbatch --parsable prints: "<job id>" or "<job id>;<cluster>". Anything else (a warning, a
// wrapper's sentence) is no job id, and nothing of it is used as one.
bool parsable_job_id(const std::string& text) {
  static const std::regex form("^[0-9]+(;[A-Za-z0-9_.-]+)?$");
  return std::regex_match(text, form);
}

// The #SBATCH lines of one settings object (the manifest's slurm block or one of its per-kind
// blocks); later lines override earlier ones, as sbatch reads them.
std::string sbatch_lines(const json& s) {
  std::string out;
  static const std::map<std::string, std::string> options = {{"partition", "--partition"},
                                                             {"time", "--time"},
                                                             {"mem", "--mem"},
                                                             {"account", "--account"},
                                                             {"gres", "--gres"},
                                                             {"qos", "--qos"},
                                                             {"cpus_per_task", "--cpus-per-task"}};
  for (const auto& [key, flag] : options)
    if (s.contains(key))
      out +=
          "#SBATCH " + flag + "=" + (s[key].is_string() ? s[key].get<std::string>() : s[key].dump()) + "\n";
  for (const auto& e : s.value("extra", json::array())) out += "#SBATCH " + e.get<std::string>() + "\n";
  return out;
}

// squeue's view of these jobs: id -> {state, reason}; ids it no longer lists are finished.
std::map<std::string, std::pair<std::string, std::string>> queue_states(
    const std::vector<std::string>& jobs) {
  std::map<std::string, std::pair<std::string, std::string>> out;
  std::string ids;
  for (const auto& j : jobs)
    if (parsable_job_id(j)) ids += (ids.empty() ? "" : ",") + j;  // jobs.json is a file: an odd id is no id
  if (ids.empty()) return out;
  const char* squeue_env =
      std::getenv("PRIORLAB_SQUEUE");  // a stand-in squeue (a program, not a command line)
  int code = 0;
  std::string text = run_command(
      {squeue_env && *squeue_env ? squeue_env : "squeue", "-h", "-o", "%i|%T|%r", "-j", ids}, &code);
  std::stringstream lines(text);
  std::string line;
  while (std::getline(lines, line)) {
    auto a = line.find('|'), b = line.rfind('|');
    if (a == std::string::npos || a == b) continue;
    out[line.substr(0, a)] = {line.substr(a + 1, b - a - 1), line.substr(b + 1)};
  }
  return out;
}

// A stage's entry in jobs.json: its folder and kind (a run folder holds both train and eval).
std::string job_key(const std::string& dir, const std::string& kind) { return dir + "#" + kind; }

json read_jobs(const fs::path& root) {
  std::error_code ec;
  fs::path file = root / "jobs.json";
  if (!fs::exists(file, ec)) return json::object();
  json j = read_json_file(file.string());
  return j.is_object() ? j : json::object();  // stage dir -> {job, kind, key, submitted}
}
// What every stage's batch script shares: the submission's settings.
struct BatchSettings {
  std::string name;  // the manifest's, in the job names
  fs::path root;     // OUT/slurm
  int cpus, threads, grace;
  json settings;  // the manifest's slurm block
  std::vector<std::string> sbatch_args;
  std::string executable;
};

// One stage's batch script: its #SBATCH lines, then the stage process in the background so that
// the script can forward USR1 (the time limit is near) and TERM (pre-emption, scancel) to it; a
// train stage that checkpointed on one of them goes back to the queue and resumes.
std::string batch_script(const Stage& s, const BatchSettings& b, const std::string& spec_file) {
  const std::string kind = to_string(s.kind);
  const fs::path& root = b.root;
  const json& settings = b.settings;
  const int cpus = b.cpus, threads = b.threads, grace = b.grace;
  const std::string& name = b.name;
  const bool requeueable = s.kind == StageKind::train;
  std::string script = "#!/bin/bash\n";
  script += "#SBATCH --job-name=priorlab-" + name + "-" + kind + "-" + s.key.substr(0, 8) + "\n";
  script += "#SBATCH --output=" + (root / "logs").string() + "/" + kind + "-" + s.key + ".out\n";
  script += "#SBATCH --cpus-per-task=" + std::to_string(cpus) + "\n";
  if (requeueable) {
    script += "#SBATCH --requeue\n";
    script += "#SBATCH --signal=B:USR1@" + std::to_string(grace) + "\n";
  }
  script += sbatch_lines(settings);
  script += sbatch_lines(settings.value(kind, json::object()));
  for (const auto& a : b.sbatch_args) script += "#SBATCH " + a + "\n";
  script += "export OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=" + std::to_string(threads) + "\n";
  script += "spec=" + shell_quote(spec_file) + "\n";
  script += "dir=" + shell_quote(s.dir) + "\n";
  script += shell_quote(b.executable) + " _stage --spec \"$spec\" >>\"$dir/log.txt\" 2>&1 &\n";
  script += "child=$!\n";
  script += "requeue=0\n";
  // USR1: the time limit is near; TERM: pre-emption or scancel. Either way the stage
  // checkpoints and stops; a train job then goes back to the queue and resumes.
  script += "trap 'requeue=1; kill -TERM \"$child\" 2>/dev/null' USR1 TERM\n";
  script += "code=0\n";
  script += "while :; do wait \"$child\"; code=$?; kill -0 \"$child\" 2>/dev/null || break; done\n";
  if (requeueable) {
    script += "if [ \"$requeue\" = 1 ] && [ \"$code\" -eq 130 ]; then\n";
    script +=
        "  echo \"$(date -u +%FT%TZ) [slurm] checkpointed before the time limit or pre-emption: requeued "
        "as job $SLURM_JOB_ID\" >>\"$dir/log.txt\"\n";
    script += "  scontrol requeue \"$SLURM_JOB_ID\" >>\"$dir/log.txt\" 2>&1\n";
    script += "  exit 0\n";
    script += "fi\n";
  }
  script += "exit \"$code\"\n";
  return script;
}

// Submits a script with sbatch --parsable after the jobs in `deps` (":id:id"); returns "" and
// sets *job, or the reason it failed.
std::string submit_batch_script(const std::string& sbatch, const std::string& deps, const std::string& script,
                                std::string* job) {
  std::vector<std::string> command = {sbatch, "--parsable"};
  if (!deps.empty()) {
    command.push_back("--dependency=afterok" + deps);
    command.push_back("--kill-on-invalid-dep=yes");
  }
  command.push_back(script);
  ProcessResult r = run_process(command, {StderrTo::capture, ""});
  std::string out = r.out;
  while (!out.empty() && (out.back() == '\n' || out.back() == '\r' || out.back() == ' ')) out.pop_back();
  if (!r.failure.empty()) return "sbatch did not start: " + r.failure;
  if (r.exit_code != 0)
    return "sbatch failed (exit " + std::to_string(r.exit_code) + "): " + one_line(r.err + " " + r.out);
  if (!parsable_job_id(out))
    return "sbatch --parsable printed no job id (<digits>[;cluster]): '" + one_line(out) + "'";
  *job = out.substr(0, out.find(';'));
  return "";
}

// What would make a batch script wrong, refused before anything is written: the manifest's
// slurm block, each --sbatch option, and an output folder a script cannot name.
void check_submission(const json& settings, const Manifest& manifest, const RunOptions& options,
                      const Plan& plan, const fs::path& root) {
  check_sbatch_settings(settings, "/slurm", manifest.file);
  for (const auto& a : options.sbatch_args) {
    const std::string problem = has_control_character(a)   ? sbatch_value_problem(a, true)
                                : a.empty() || a[0] != '-' ? "is not an sbatch option (it must start with -)"
                                                           : "";
    if (!problem.empty()) throw UserError("--sbatch " + one_line(a, 80) + ": " + problem);
  }
  // The folder is named on #SBATCH lines (the job logs) and in the script's commands.
  if (has_control_character(fs::absolute(root).string()))
    throw UserError(one_line(plan.out_dir, 120) +
                    ": an output folder whose path has control characters cannot be named in a batch script");
}

}  // namespace

int submit_slurm(Plan& plan, const Manifest& manifest, const RunOptions& options) {
  fs::path root = fs::path(plan.out_dir) / "slurm";
  const json settings =
      manifest.runs.empty() ? json::object() : manifest.runs[0].config.value("slurm", json::object());
  check_submission(settings, manifest, options, plan, root);
  fs::create_directories(root / "logs");
  write_plan(plan);
  const int cpus = settings.value("cpus_per_task", options.cores > 0 ? options.cores : 1);
  const int threads =
      threads_per_job(manifest.runs.empty() ? 0 : manifest.runs[0].config.value("threads", 0), 1, cpus);
  const int grace = settings.value("signal_grace_s", 300);
  const char* sbatch_env =
      std::getenv("PRIORLAB_SBATCH");  // a stand-in sbatch (a program, not a command line)
  const std::string sbatch = sbatch_env && *sbatch_env ? sbatch_env : "sbatch";
  const std::string name = manifest.document.value("name", std::string("x"));

  // Jobs of an earlier submission still in the queue are reused (as dependencies), not doubled.
  json jobs = read_jobs(root);
  std::vector<std::string> known;
  for (auto it = jobs.begin(); it != jobs.end(); ++it) known.push_back(it.value()["job"].get<std::string>());
  auto queued = queue_states(known);

  std::map<int, std::string> job_of;  // stage index -> job id (this submission or a queued one)
  int submitted = 0, reused = 0;
  for (std::size_t i = 0; i < plan.stages.size(); ++i) {
    const Stage& s = plan.stages[i];
    if (s.state == StageState::cached) continue;
    if (jobs.contains(job_key(s.dir, to_string(s.kind)))) {
      const json& j = jobs[job_key(s.dir, to_string(s.kind))];
      if (j.value("key", "") == s.key && queued.count(j["job"].get<std::string>())) {
        job_of[static_cast<int>(i)] = j["job"].get<std::string>();
        ++reused;
        continue;
      }
    }
    fs::create_directories(s.dir);
    const std::string kind = to_string(s.kind);
    std::string spec_file = (fs::path(s.dir) / ("stage-" + kind + ".json")).string();
    write_json_file(spec_file, stage_spec(plan, manifest, static_cast<int>(i), threads));
    const std::string script = batch_script(
        s, {name, root, cpus, threads, grace, settings, options.sbatch_args, options.executable}, spec_file);
    fs::path script_file = root / (kind + "-" + s.key + ".sbatch");
    write_text_file(script_file.string(), script);
    std::string deps;
    for (int in : s.inputs)
      if (job_of.count(in)) deps += ":" + job_of[in];
    std::string job;
    const std::string failure = submit_batch_script(sbatch, deps, script_file.string(), &job);
    if (!failure.empty()) {
      std::fprintf(stderr, "priorlab: %s: %s\n", script_file.c_str(), failure.c_str());
      write_json_file((root / "jobs.json").string(), jobs);
      return 1;
    }
    job_of[static_cast<int>(i)] = job;
    jobs[job_key(s.dir, kind)] = {{"job", job},
                                  {"kind", kind},
                                  {"key", s.key},
                                  {"script", script_file.string()},
                                  {"submitted", now_iso8601()}};
    ++submitted;
    if (!options.quiet)
      std::printf("submitted %s %s: job %s%s\n", kind.c_str(), fs::path(s.dir).filename().c_str(),
                  job.c_str(), deps.empty() ? "" : (" after" + deps).c_str());
  }
  write_json_file((root / "jobs.json").string(), jobs);
  if (submitted == 0 && reused == 0)
    std::printf("nothing to submit: every stage is cached\n");
  else
    std::printf("submitted %d job(s)%s\n", submitted,
                reused ? (", " + std::to_string(reused) + " already queued").c_str() : "");
  return 0;
}

json run_status(const std::string& out_dir) {
  const std::vector<std::string> plans = plan_files(out_dir);
  if (plans.empty())
    throw UserError(out_dir + ": no plan.json or plans/ (not an output folder of priorlab run)");
  json jobs = read_jobs(fs::path(out_dir) / "slurm");
  std::vector<std::string> ids;
  for (auto it = jobs.begin(); it != jobs.end(); ++it) ids.push_back(it.value()["job"].get<std::string>());
  auto queued = queue_states(ids);
  json runs = json::array();
  std::set<std::string> seen;
  for (const auto& file : plans) {
    json plan = read_json_file(file);
    for (const auto& run : plan["runs"]) {
      if (!seen.insert(run["dir"].get<std::string>() + "|" + run["label"].get<std::string>()).second)
        continue;
      json stages = json::array();
      for (const auto& index : run["stages"]) {
        const json& s = plan["stages"][index.get<std::size_t>()];
        const std::string kind = s["kind"], dir = s["dir"];
        json st = read_stage_status(dir, kind);
        json entry = {{"kind", kind}, {"key", s["key"]}};
        std::string state = "todo";
        if (st.value("key", "") == s["key"]) {
          const std::string status = st.value("status", "");
          if (status == "complete")
            state = "done";
          else if (status == "failed")
            state = "failed", entry["reason"] = st.value("error", std::string("(no reason recorded)"));
          else if (status == "interrupted")
            state = "interrupted";
          else if (status == "pruned" && st.contains("pruned")) {
            // Stopped for good by a search's pruner (sweep.search.pruner), its checkpoint kept.
            state = "pruned";
            const json& p = st["pruned"];
            entry["reason"] = "trial " + std::to_string(p.value("trial", -1)) + " of study " +
                              p.value("study", std::string("?")) + ", at step " +
                              std::to_string(p.value("step", 0L));
          } else if (status == "running")
            state = "running";
        }
        const std::string entry_key = job_key(dir, kind);
        if (jobs.contains(entry_key) && jobs[entry_key].value("key", "") == s["key"]) {
          const std::string job = jobs[entry_key]["job"];
          entry["job"] = job;
          auto q = queued.find(job);
          if (q != queued.end() && state != "done" && state != "failed") {
            state = q->second.first == "RUNNING" ? "running" : "queued";
            entry["queue"] = q->second.first;
            if (q->second.second != "None") entry["queue_reason"] = q->second.second;
          } else if (q == queued.end() && (state == "todo" || state == "running")) {
            // Gone from the queue without finishing: cancelled (a failed input) or killed.
            entry["reason"] = state == "todo"
                                  ? "never ran: its job left the queue (a failed input cancels its readers)"
                                  : "its job left the queue while the stage was running";
            state = "failed";
          }
        }
        if (state == "running") {
          std::error_code ec;
          fs::path progress = fs::path(dir) / "progress.json";
          if (fs::exists(progress, ec)) {
            try {
              json p = read_json_file(progress.string());
              entry["progress"] = {{"done", p.value("done", 0L)}, {"total", p.value("total", 0L)}};
            } catch (const UserError&) {
            }
          }
        }
        entry["state"] = state;
        stages.push_back(entry);
      }
      runs.push_back({{"label", run["label"]},
                      {"dir", run["dir"]},
                      {"method", run.value("method", "")},
                      {"task", run.value("task", "")},
                      {"seed", run.value("seed", 0)},
                      {"stages", stages}});
    }
  }
  return {{"out_dir", out_dir}, {"runs", runs}};
}

std::string format_status(const json& status) {
  std::string out;
  std::map<std::string, int> totals;
  for (const auto& run : status["runs"]) {
    out += run["label"].get<std::string>().empty() ? std::string("run") : run["label"].get<std::string>();
    out += "\n";
    for (const auto& s : run["stages"]) {
      std::string line = "  " + s["kind"].get<std::string>() + " " + s["state"].get<std::string>();
      if (s.contains("progress"))
        line += " (" + std::to_string(s["progress"]["done"].get<long>()) + "/" +
                std::to_string(s["progress"]["total"].get<long>()) + ")";
      if (s.contains("job")) line += " job " + s["job"].get<std::string>();
      if (s.contains("queue_reason")) line += " [" + s["queue_reason"].get<std::string>() + "]";
      if (s.contains("reason")) line += ": " + s["reason"].get<std::string>();
      out += line + "\n";
      ++totals[s["state"].get<std::string>()];
    }
  }
  std::string summary;
  for (const auto& [state, n] : totals)
    summary += (summary.empty() ? "" : ", ") + std::to_string(n) + " " + state;
  return out + "stages: " + (summary.empty() ? "none" : summary) + "\n";
}

}  // namespace priorlab
