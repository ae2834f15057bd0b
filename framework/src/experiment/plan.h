// The stage graph of a manifest: demos -> prior -> train -> eval, each keyed by the hash of its
// resolved config and its inputs' keys, so that stages shared by several runs of a sweep run
// once and finished stages are found again on a rerun.
#pragma once

#include <string>
#include <vector>

#include "experiment/manifest.h"

namespace priorlab {

enum class StageKind { demos, prior, train, eval };
const char* to_string(StageKind kind);
bool parse_stage_kind(const std::string& text, StageKind* kind);

// partial: a train stage with a checkpoint. recorded: done in the results ledger and not run: a
// train or eval stage whose run the ledger holds (a train stage only when every eval of it is
// done too), a demos or prior stage whose every reader is done, one of them recorded.
enum class StageState { todo, partial, cached, recorded };
const char* to_string(StageState state);

struct Stage {
  StageKind kind;
  std::string key;          // 16 hex digits
  std::string dir;          // absolute folder of its outputs
  json config;              // what the stage needs (and what its key hashes)
  std::vector<int> inputs;  // indices of the stages it reads
  std::vector<int> runs;    // indices of the runs that use it
  StageState state = StageState::todo;
};

struct Plan {
  std::string manifest;
  std::string name;  // the manifest's name: its plan is kept as plans/<name>.json in out_dir
  std::string out_dir;
  std::string ledger_dir;  // the results ledger consulted (absolute), "" for none
  std::vector<RunSpec> runs;
  std::vector<std::string> run_dirs;  // per run: its run folder (train and eval outputs)
  std::vector<Stage> stages;          // inputs before their readers
  json to_json() const;
};

// out_dir defaults to the manifest's out_dir, else runs/<manifest name>, relative to the working
// directory; ledger_dir to the manifest's "ledger" (relative to the manifest's folder); "none"
// consults no ledger.
Plan make_plan(const Manifest& manifest, const std::string& out_dir, const std::string& ledger_dir = "");
// Looks at the out folder (and the ledger) to mark stages cached, partial or recorded.
void refresh_states(Plan& plan);
// plans/<name>.json: `latest` (a plan's to_json) with the runs and stages of `earlier` (the file
// as it was) that `latest` does not have, by folder, renumbered; `latest` alone when `earlier` is
// not an object.
json merge_plan_documents(const json& earlier, const json& latest);

// Writes plan.json (the latest plan) and plans/<name>.json (this manifest's plan, so that a
// report over a folder that several manifests share finds every manifest's runs and labels).
void write_plan(const Plan& plan);

// The plan files of an output folder (or a ledger): plans/*.json sorted, else the older single
// plan.json; empty for a folder that is neither.
std::vector<std::string> plan_files(const std::string& out_dir);

// A stage is finished when its folder says so (status complete with the same key).
bool stage_finished(const Stage& stage);

// What an eval stage's key hashes: the eval settings (less videos, pictures of the same episodes),
// the train stage's key, and for an unseeded run (whose train key has no seed) the run seed that
// draws the test episodes.
json eval_stage_config(const json& run_config, const std::string& train_key, bool seeded);

// The folder name of a run: a readable label and the train key, e.g. "seed=1-3fa9c2d0e1b2a4c5".
std::string run_folder_name(const RunSpec& run, const std::string& train_key);

}  // namespace priorlab
