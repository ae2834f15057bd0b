// Run records: provenance.json (with per-stage status), metrics.csv, checkpoints.
#pragma once

#include <cstdio>
#include <string>
#include <vector>

#include "json_util.h"

namespace priorlab {

// What every record carries: git commit and dirty flag of the priorlab sources, host, versions.
json provenance_base();
std::string now_iso8601();
// Runs a shell command and returns its standard output without trailing blanks; the exit status
// (as pclose returns it) goes to *exit_status when given.
std::string run_command(const std::string& command, int* exit_status = nullptr);

// provenance.json's "stages"/<kind> entry ({} when absent).
json read_stage_status(const std::string& dir, const std::string& kind);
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
  std::FILE* file_ = nullptr;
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
