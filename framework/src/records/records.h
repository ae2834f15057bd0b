// Run records: provenance.json (with per-stage status), metrics.csv, checkpoints.
#pragma once

#include <array>
#include <functional>

#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "core/json_util.h"

namespace priorlab {

// What every record carries: git commit and dirty flag of the priorlab sources, host, versions.
json provenance_base();
std::string now_iso8601();
// Runs a program with these arguments (no shell: process.h) and returns its standard output
// without trailing blanks, its standard error discarded; the exit status (128 + N after signal N,
// -1 when it did not start) goes to *exit_status when given.
std::string run_command(const std::vector<std::string>& argv, int* exit_status = nullptr);

// provenance.json's "stages"/<kind> entry ({} when absent).
json read_stage_status(const std::string& dir, const std::string& kind);
// Whether a stage's entry (read_stage_status, or provenance.json's stages.KIND) says it finished
// with this key: the one test of "done" for the plan, the stage process and the ledger.
inline bool stage_status_complete(const json& status, const std::string& key) {
  return status.value("status", std::string()) == "complete" && status.value("key", std::string()) == key;
}
// Merges `fields` into provenance.json's "stages"/<kind> and recomputes the folder's overall
// status; creates the file from `base` when missing.
void update_stage_status(const std::string& dir, const std::string& kind, const json& fields,
                         const json& base = json::object());

bool has_checkpoint(const std::string& run_dir);

// metrics.csv: one row per finished episode, flushed at once so that a kill loses none.
class MetricsWriter {
 public:
  static const char* header();
  // Opens run_dir/metrics.csv, keeping the first `keep_episodes` rows (those the checkpoint
  // knows about); a fresh file gets the header.
  MetricsWriter(const std::string& path, long keep_episodes);
  ~MetricsWriter();
  void append(long step, long episode, double episode_return, bool success, long length,
              double rolling_success_rate, const std::string& outcome);

 private:
  std::string path_;
  int file_ = -1;  // O_APPEND
};

// updates.csv: the training diagnostics an agent reports from its updates (Agent::observe's
// Metrics: losses, KL to the prior, lambda or temperature, Q mean, policy std, discriminator
// accuracy, ...), averaged over every `every` updates. Columns: step, updates (in this run), the
// timing columns (since the previous row, not reproducible: wall_s, steps_per_s and the time
// split, kTimingColumns), then the metric names in alphabetical order as the first row had them
// (a metric named step or updates is dropped: those columns are the writer's); a name the header
// lacks is not written, one missing from a row is left empty. Numbers as in metrics.csv. The
// partial window is part of the loop's checkpoint (window_json), so a resumed run writes the rows
// the uninterrupted one would have (timing columns aside). A file whose header has fewer of the
// leading columns (one written before the time split) keeps its header's columns when resumed.
class UpdatesWriter {
 public:
  // The time split: seconds by part since the previous row, from the agent's profile (update_s,
  // prior_s) and the loop (observe_s: all of the agent's observe(), the two before included;
  // act_s; env_s: resets and steps); other_s is the row's wall_s less observe_s, act_s and env_s
  // (records, checkpoints, the best policy's saves, the loop itself). A part the source does not
  // give is left empty.
  static constexpr std::array<const char*, 8> kTimingColumns = {
      "wall_s", "steps_per_s", "update_s", "prior_s", "observe_s", "act_s", "env_s", "other_s"};
  static bool is_timing_column(const std::string& name);
  using TimeSplit = std::function<std::map<std::string, double>()>;

  // Opens run_dir/updates.csv, keeping the rows up to step keep_until_step (the checkpoint's).
  UpdatesWriter(const std::string& path, long keep_until_step, long every);
  ~UpdatesWriter();
  // What each row's split is read from: called once per row, it returns each part's seconds
  // since its previous call.
  void set_time_split(TimeSplit split) { split_ = std::move(split); }
  // One update's metrics at environment step `step`; writes a row once `every` are summed.
  void add(long step, const std::map<std::string, double>& metrics);
  json window_json() const;
  void restore_window(const json& window);

 private:
  void write_row(long step);
  std::string path_;
  int file_ = -1;  // O_APPEND
  long every_ = 100, updates_ = 0, count_ = 0, last_step_ = 0;
  std::vector<std::string> fixed_;    // step, updates and the timing columns the header has
  std::vector<std::string> columns_;  // metric names of the header; empty until the first row
  std::map<std::string, double> sums_;
  std::map<std::string, long> counts_;
  double last_time_ = 0;
  TimeSplit split_;
};

struct MetricsRow {
  long step = 0, episode = 0, length = 0;
  double episode_return = 0, rolling_success_rate = 0;
  bool success = false;
  std::string outcome;
};
// Throws UserError naming the file and line for a malformed row.
std::vector<MetricsRow> read_metrics(const std::string& path);

}  // namespace priorlab
