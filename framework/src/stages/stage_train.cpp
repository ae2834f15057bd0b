// The train stage: the environment loop that feeds an agent, with metrics.csv, checkpoints at
// episode boundaries and exact resume. Episodes are seeded from (run seed, episode index), so a
// run resumed from a checkpoint replays the very episodes the uninterrupted run would have.
// Beside the checkpoint it keeps the policy with the best training return, as the reference's
// trainer does (docs/reference/paper.md, Best training return): once more than 20 episodes have
// finished, whenever the mean return of the last 20 is at least the best so far (ties go to the
// later one), the policy is saved to best/ with best.json (step, episode, score).
#include <deque>
#include <filesystem>
#include <numeric>
#include <vector>

#include "core/sha256.h"
#include "priorlab/episode.h"
#include "records/checksums.h"
#include "records/records.h"
#include "stages/stage.h"

namespace priorlab {
namespace fs = std::filesystem;

namespace {

constexpr std::size_t kBestWindow = 20;
// The layout of checkpoint/ (state.json's fields, agent/ beside it, checksums.json over both).
// Resume refuses another version rather than guess at it.
constexpr int kCheckpointFormat = 1;

struct LoopState {
  long step = 0;
  long episode = 0;                   // finished episodes
  long last_checkpoint = 0;           // step of the last checkpoint
  std::deque<int> recent;             // successes of the last rolling_window episodes
  json updates_window;                // updates.csv's partial average (UpdatesWriter::window_json)
  std::deque<double> recent_returns;  // returns of the last kBestWindow episodes
  json best;                          // best.json of the best policy so far; null before the first
  bool in_records = false;            // a fault now is in an episode's records, not in its steps

  json to_json() const {
    return {{"step", step},
            {"episode", episode},
            {"last_checkpoint", last_checkpoint},
            {"recent", std::vector<int>(recent.begin(), recent.end())},
            {"updates_window", updates_window},
            {"recent_returns", std::vector<double>(recent_returns.begin(), recent_returns.end())},
            {"best", best}};
  }
  static LoopState from_json(const json& j) {
    LoopState s;
    s.step = j.at("step").get<long>();
    s.episode = j.at("episode").get<long>();
    s.last_checkpoint = j.at("last_checkpoint").get<long>();
    for (int v : j.at("recent").get<std::vector<int>>()) s.recent.push_back(v);
    s.updates_window = j.value("updates_window", json(nullptr));
    for (double v : j.value("recent_returns", std::vector<double>())) s.recent_returns.push_back(v);
    s.best = j.value("best", json(nullptr));
    return s;
  }
  // What the progress line and progress.json show beside the step count.
  json progress() const { return {{"episode", episode}, {"rolling_success", rolling_rate()}}; }
  double rolling_rate() const {
    if (recent.empty()) return 0.0;
    return std::accumulate(recent.begin(), recent.end(), 0.0) / static_cast<double>(recent.size());
  }
};

// The append-only records as the checkpoint finds them: their rows so far and a SHA-256 of them,
// so that a resume checks that the rows it keeps (those up to the checkpoint) are the ones that
// were written. updates.csv is digested less its timing columns (its header names them), which
// differ from run to run: the checkpoint of a run is the same bytes however fast it ran.
struct RecordsDigest {
  long rows = 0;
  std::string sha256;
};
std::vector<std::string> fields(const std::string& row) {
  std::vector<std::string> out;
  std::size_t at = 0;
  for (std::size_t comma; (comma = row.find(',', at)) != std::string::npos; at = comma + 1)
    out.push_back(row.substr(at, comma - at));
  out.push_back(row.substr(at));
  return out;
}
RecordsDigest digest_rows(const std::string& text, bool drop_timing, long max_rows) {
  RecordsDigest d;
  Sha256 hash;
  std::size_t at = 0;
  std::vector<bool> timing;  // per column of the header
  for (long line = 0; at < text.size() && (max_rows < 0 || line <= max_rows); ++line) {
    const std::size_t end = text.find('\n', at);
    if (end == std::string::npos) break;  // a row cut short is no row
    std::string row = text.substr(at, end - at);
    if (drop_timing) {
      const std::vector<std::string> values = fields(row);
      if (line == 0)
        for (const auto& name : values) timing.push_back(UpdatesWriter::is_timing_column(name));
      row.clear();
      for (std::size_t i = 0; i < values.size(); ++i)
        if (i >= timing.size() || !timing[i]) row += (i == 0 ? "" : ",") + values[i];
    }
    hash.update(row + "\n");
    if (line > 0) ++d.rows;  // the header is not a row
    at = end + 1;
  }
  d.sha256 = hash.hex();
  return d;
}
json records_so_far(const std::string& dir) {
  json records = json::object();
  for (const char* name : {"metrics.csv", "updates.csv"}) {
    const fs::path file = fs::path(dir) / name;
    std::error_code ec;
    if (!fs::exists(file, ec)) continue;
    const RecordsDigest d =
        digest_rows(read_text_file(file.string()), std::string(name) == "updates.csv", -1);
    records[name] = {{"rows", d.rows}, {"sha256_of_rows", d.sha256}};
  }
  return records;
}

// On resume: the first rows of each record are what the checkpoint saw, else the file was changed
// or damaged since, and the run would continue from rows it never wrote.
void verify_records_prefix(const std::string& dir, const json& records, long step) {
  for (const auto& [name, want] : records.items()) {
    const fs::path file = fs::path(dir) / name;
    const long rows = want.at("rows").get<long>();
    std::error_code ec;
    const std::string text = fs::exists(file, ec) ? read_text_file(file.string()) : std::string();
    const RecordsDigest d = digest_rows(text, name == "updates.csv", rows);
    if (d.rows < rows || d.sha256 != want.at("sha256_of_rows").get<std::string>())
      throw UserError(file.string() + ": its first " + std::to_string(rows) +
                      " rows (those up to the checkpoint at step " + std::to_string(step) +
                      ") differ from what the checkpoint recorded: the file was changed " +
                      "or damaged; restore it, or delete the run folder to start again");
  }
}

// Writes the agent and the loop state beside the old checkpoint, then swaps them in, so that a
// kill at any moment leaves one complete checkpoint.
void write_checkpoint(const std::string& dir, const Agent& agent, const LoopState& state,
                      const std::string& key) {
  fs::path root = dir;
  fs::path tmp = root / "checkpoint.tmp", cur = root / "checkpoint", old = root / "checkpoint.old";
  fs::remove_all(tmp);
  fs::create_directories(tmp / "agent");
  agent.save((tmp / "agent").string());
  json state_json = state.to_json();
  state_json["key"] = key;
  state_json["checkpoint_format"] = kCheckpointFormat;
  state_json["records"] = records_so_far(dir);
  write_json_file((tmp / "state.json").string(), state_json);
  write_checksums(tmp.string());  // last: a checkpoint with its checksums is a complete one
  fs::remove_all(old);
  if (fs::exists(cur)) fs::rename(cur, old);
  fs::rename(tmp, cur);
  fs::remove_all(old);
}

// The best policy so far: saved beside, then swapped in, like the checkpoint.
void write_best_policy(const std::string& dir, const Agent& agent, const json& best) {
  fs::path root = dir;
  fs::path tmp = root / "best.tmp", cur = root / "best";
  fs::remove_all(tmp);
  fs::create_directories(tmp / "agent");
  agent.save_policy((tmp / "agent").string());
  write_json_file((tmp / "best.json").string(), best);
  write_checksums(tmp.string());
  fs::remove_all(cur);
  fs::rename(tmp, cur);
}

// A checkpoint interrupted half-way through its swap is recovered from checkpoint.old.
bool find_checkpoint(const std::string& dir) {
  fs::path root = dir;
  if (fs::exists(root / "checkpoint" / "state.json")) return true;
  if (fs::exists(root / "checkpoint.old" / "state.json")) {
    fs::remove_all(root / "checkpoint");
    fs::rename(root / "checkpoint.old", root / "checkpoint");
    return true;
  }
  return false;
}

// Per step, after the agent has learnt from it: its update metrics to updates.csv, progress.
class StepRecords : public EpisodeObserver {
 public:
  StepRecords(const AgentFeed& feed, LoopState& state, UpdatesWriter& updates, ProgressFile& progress)
      : feed_(feed), state_(state), updates_(updates), progress_(progress) {}
  void on_step(const Environment&, const StepView&) override {
    updates_.add(state_.step + 1, feed_.metrics());
    ++state_.step;
    // Rate-limited inside (one clock read per step): long episodes show progress too.
    progress_.update(state_.step, state_.progress());
  }

 private:
  const AgentFeed& feed_;
  LoopState& state_;
  UpdatesWriter& updates_;
  ProgressFile& progress_;
};

// A finished episode in metrics.csv, with the rolling success over the last `window` episodes.
// An episode the step budget or a hard stop cut short is not recorded.
class EpisodeRecords : public EpisodeObserver {
 public:
  EpisodeRecords(LoopState& state, MetricsWriter& metrics, std::size_t window)
      : state_(state), metrics_(metrics), window_(window) {}
  void on_end(const Environment&, const EpisodeEnd& end) override {
    if (!end.done()) return;
    state_.in_records = true;
    ++state_.episode;
    const bool success = end.result.outcome == Outcome::success;
    state_.recent.push_back(success ? 1 : 0);
    while (state_.recent.size() > window_) state_.recent.pop_front();
    metrics_.append(state_.step, state_.episode, end.episode_return, success, end.length,
                    state_.rolling_rate(), to_string(end.result.outcome));
  }

 private:
  LoopState& state_;
  MetricsWriter& metrics_;
  std::size_t window_;
};

// The policy with the best training return, as the reference's trainer keeps it (the file's
// header says when it is saved).
class BestPolicyKeeper : public EpisodeObserver {
 public:
  BestPolicyKeeper(LoopState& state, const Agent& agent, std::string dir)
      : state_(state), agent_(agent), dir_(std::move(dir)) {}
  void on_end(const Environment&, const EpisodeEnd& end) override {
    if (!end.done()) return;
    state_.recent_returns.push_back(end.episode_return);
    while (state_.recent_returns.size() > kBestWindow) state_.recent_returns.pop_front();
    if (state_.episode <= static_cast<long>(kBestWindow)) return;
    double score = std::accumulate(state_.recent_returns.begin(), state_.recent_returns.end(), 0.0) /
                   static_cast<double>(state_.recent_returns.size());
    if (state_.best.is_null() || score >= state_.best["score"].get<double>()) {
      state_.best = {
          {"step", state_.step}, {"episode", state_.episode}, {"score", score}, {"window", kBestWindow}};
      write_best_policy(dir_, agent_, state_.best);
    }
  }

 private:
  LoopState& state_;
  const Agent& agent_;
  std::string dir_;
};

// After each finished episode: the progress line, and a checkpoint every `every` steps or when a
// stop was asked for (then stopping() is true). A checkpoint that could not be written (a full
// disk) leaves the previous one, and says so.
class Checkpointer : public EpisodeObserver {
 public:
  Checkpointer(LoopState& state, const Agent& agent, UpdatesWriter& updates, ProgressFile& progress,
               std::string dir, std::string key, long every)
      : state_(state),
        agent_(agent),
        updates_(updates),
        progress_(progress),
        dir_(std::move(dir)),
        key_(std::move(key)),
        every_(every) {}
  void on_end(const Environment&, const EpisodeEnd& end) override {
    if (!end.done()) return;
    progress_.update(state_.step, state_.progress());
    stopping_ = stop_level() >= 1;
    if (stopping_ || state_.step - state_.last_checkpoint >= every_) checkpoint_now();
  }
  void checkpoint_now() {
    const long previous = state_.last_checkpoint;
    state_.last_checkpoint = state_.step;
    state_.updates_window = updates_.window_json();
    try {
      write_checkpoint(dir_, agent_, state_, key_);
    } catch (...) {
      state_.last_checkpoint = previous;
      throw;
    }
  }
  bool stopping() const { return stopping_; }

 private:
  LoopState& state_;
  const Agent& agent_;
  UpdatesWriter& updates_;
  ProgressFile& progress_;
  std::string dir_, key_;
  long every_;
  bool stopping_ = false;
};

// Resumes `state` and the agent from the stage's checkpoint, if there is one.
void resume(StageRun& stage, Agent& agent, LoopState& state, const std::string& key) {
  if (!find_checkpoint(stage.dir)) return;
  const fs::path checkpoint = fs::path(stage.dir) / "checkpoint";
  if (!verify_checksums(checkpoint.string(), "checkpoint"))
    stage.log.write(LogLevel::warning, "train",
                    checkpoint.string() + " has no checksums (written before they were): resuming unchecked");
  json saved = read_json_file((checkpoint / "state.json").string());
  if (saved.value("checkpoint_format", kCheckpointFormat) != kCheckpointFormat)
    throw UserError(checkpoint.string() + ": checkpoint format " + saved["checkpoint_format"].dump() +
                    ", this priorlab resumes format " + std::to_string(kCheckpointFormat));
  if (saved.value("key", std::string()) != key)
    throw UserError(stage.dir + "/checkpoint: belongs to another configuration (key " +
                    saved.value("key", std::string("?")) + ", expected " + key + ")");
  state = LoopState::from_json(saved);
  verify_records_prefix(stage.dir, saved.value("records", json::object()), state.step);
  agent.load((checkpoint / "agent").string());
  stage.log.info("train", "resuming at step " + std::to_string(state.step) + ", episode " +
                              std::to_string(state.episode));
}

// The message of a fault that stopped the loop: where the run was, and what is left of it.
std::string train_fault(const StageRun& stage, const LoopState& state, const std::string& what) {
  const fs::path checkpoint = fs::path(stage.dir) / "checkpoint";
  std::string kept = fs::exists(checkpoint / "state.json")
                         ? "the last good checkpoint, at step " + std::to_string(state.last_checkpoint) +
                               " (" + checkpoint.string() + "), is kept"
                         : "no checkpoint had been written yet";
  const std::string where = !state.in_records
                                ? "at step " + std::to_string(state.step + 1) + " (episode " +
                                      std::to_string(state.episode + 1) + ")"
                                : "after step " + std::to_string(state.step) + " (the end of episode " +
                                      std::to_string(state.episode) + ")";
  return "train stopped " + where + ": " + what + "; " + kept;
}

}  // namespace

int run_train_stage(StageRun& stage) {
  const json& train = stage.run["train"];
  const long steps = train["steps"].get<long>();
  const Split split = train.at("split").get<std::string>() == "test" ? Split::test : Split::train;
  const std::uint64_t seed = stage.run.at("seed").get<std::uint64_t>();
  const std::string key = stage.spec["key"].get<std::string>();

  write_json_file((fs::path(stage.dir) / "config.json").string(), stage.run);
  auto env = stage.registry.create_as<Environment>(ComponentKind::environment, stage.run["env"],
                                                   stage.context(seeds::train_env));
  auto agent = stage.make_agent(env->spec());
  LoopState state;
  resume(stage, *agent, state, key);

  MetricsWriter metrics((fs::path(stage.dir) / "metrics.csv").string(), state.episode);
  UpdatesWriter updates((fs::path(stage.dir) / "updates.csv").string(), state.step,
                        train.at("updates_every").get<long>());
  updates.restore_window(state.updates_window);
  ProgressFile progress(stage.dir, "train", steps);
  AgentFeed feed(*agent);
  EpisodeDriver driver(*env);
  // Each row's time split (docs/run_folder.md): the agent's parts since its last profile reset,
  // the loop's since the previous row.
  agent->reset_profile();
  updates.set_time_split([&, last = EpisodeDriver::Times{}, last_observe = 0.0]() mutable {
    std::map<std::string, double> split = agent->profile();
    agent->reset_profile();
    const EpisodeDriver::Times now = driver.times();
    split["observe_s"] = feed.observe_s() - last_observe;
    split["act_s"] = now.act_s - last.act_s;
    split["env_s"] = now.env_s - last.env_s;
    last = now;
    last_observe = feed.observe_s();
    return split;
  });
  StepRecords step_records(feed, state, updates, progress);
  EpisodeRecords episode_records(state, metrics, train["rolling_window"].get<std::size_t>());
  BestPolicyKeeper best(state, *agent, stage.dir);
  Checkpointer checkpointer(state, *agent, updates, progress, stage.dir, key,
                            train["checkpoint_every"].get<long>());
  AgentPolicy explore(*agent, ActMode::explore);
  EpisodeLimits limits;
  limits.stop = [] { return stop_level() >= 2; };
  bool hard_stop = false;
  // A fault that cannot be caught here (thrown in a plugin's thread) is worded the same way.
  struct FaultContext {
    FaultContext(const StageRun& stage, const LoopState& state) {
      set_fault_context([&stage, &state](const std::string& why) { return train_fault(stage, state, why); });
    }
    ~FaultContext() { set_fault_context(nullptr); }
  } fault_context(stage, state);
  // Whatever stops the loop on a fault (a NaN, a plugin that throws or writes out of its
  // buffers, a write that fails) is reported with where the run was and what is left of it:
  // the last checkpoint is never touched after it was written, so a fix and a rerun resume there.
  try {
    while (state.step < steps) {
      limits.max_steps = steps - state.step;
      state.in_records = false;
      EpisodeEnd end = driver.run(explore, {seeds::train_episode(seed, state.episode), split, -1},
                                  {&feed, &step_records, &episode_records, &best, &checkpointer}, limits);
      hard_stop = end.stopped;
      if (!end.done()) break;  // the step budget (or a hard stop) cut the episode: not recorded
      // A stop asked for during the last episode finds the budget spent: finish, not interrupt.
      if (checkpointer.stopping() && state.step < steps) {
        stage.log.info("train", "stopped at step " + std::to_string(state.step) + " after a checkpoint");
        return kStageInterrupted;
      }
    }
  } catch (const std::exception& e) {
    throw std::runtime_error(train_fault(stage, state, error_text(e)));
  }
  if (hard_stop) {
    stage.log.info(
        "train", "stopped at once; the last checkpoint is at step " + std::to_string(state.last_checkpoint));
    return kStageInterrupted;
  }
  state.in_records = true;  // the budget is spent: a fault now is in the last records
  try {
    checkpointer.checkpoint_now();
    progress.update(state.step, state.progress(), true);
    env->close();
    // Sealed: ledger add, report and a rerun refuse a changed metrics.csv or updates.csv.
    write_checksums(stage.dir, seal_paths(stage.dir, "train"), seal_file("train"));
  } catch (const std::exception& e) {
    throw std::runtime_error(train_fault(stage, state, error_text(e)));
  }
  return kStageOk;
}

}  // namespace priorlab
