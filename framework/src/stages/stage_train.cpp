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
  double rolling_rate() const {
    if (recent.empty()) return 0.0;
    return std::accumulate(recent.begin(), recent.end(), 0.0) / static_cast<double>(recent.size());
  }
};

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

}  // namespace

int run_train_stage(StageRun& stage) {
  const json& train = stage.run["train"];
  const long steps = train["steps"].get<long>();
  const long checkpoint_every = train["checkpoint_every"].get<long>();
  const std::size_t window = train["rolling_window"].get<std::size_t>();
  const Split split = train.at("split").get<std::string>() == "test" ? Split::test : Split::train;
  const std::uint64_t seed = stage.run.at("seed").get<std::uint64_t>();
  const std::string key = stage.spec["key"].get<std::string>();

  write_json_file((fs::path(stage.dir) / "config.json").string(), stage.run);
  auto env = stage.registry.create_as<Environment>(ComponentKind::environment, stage.run["env"],
                                                   stage.context(seeds::train_env));
  const EnvSpec& spec = env->spec();
  auto agent = stage.make_agent(spec);

  LoopState state;
  if (find_checkpoint(stage.dir)) {
    const fs::path checkpoint = fs::path(stage.dir) / "checkpoint";
    if (!verify_checksums(checkpoint.string(), "checkpoint"))
      stage.log.write(
          LogLevel::warning, "train",
          checkpoint.string() + " has no checksums (written before they were): resuming unchecked");
    json saved = read_json_file((checkpoint / "state.json").string());
    if (saved.value("checkpoint_format", kCheckpointFormat) != kCheckpointFormat)
      throw UserError(checkpoint.string() + ": checkpoint format " + saved["checkpoint_format"].dump() +
                      ", this priorlab resumes format " + std::to_string(kCheckpointFormat));
    if (saved.value("key", std::string()) != key)
      throw UserError(stage.dir + "/checkpoint: belongs to another configuration (key " +
                      saved.value("key", std::string("?")) + ", expected " + key + ")");
    state = LoopState::from_json(saved);
    agent->load((fs::path(stage.dir) / "checkpoint" / "agent").string());
    stage.log.info("train", "resuming at step " + std::to_string(state.step) + ", episode " +
                                std::to_string(state.episode));
  }
  MetricsWriter metrics((fs::path(stage.dir) / "metrics.csv").string(), state.episode);
  UpdatesWriter updates((fs::path(stage.dir) / "updates.csv").string(), state.step,
                        train.at("updates_every").get<long>());
  updates.restore_window(state.updates_window);
  ProgressFile progress(stage.dir, "train", steps);

  // Per step, after the agent has learnt from it: its update metrics to updates.csv, progress.
  AgentFeed feed(*agent);
  struct Bookkeeping : EpisodeObserver {
    const AgentFeed& feed;
    LoopState& state;
    UpdatesWriter& updates;
    ProgressFile& progress;
    Bookkeeping(const AgentFeed& f, LoopState& s, UpdatesWriter& u, ProgressFile& p)
        : feed(f), state(s), updates(u), progress(p) {}
    void on_step(const Environment&, const StepView&) override {
      updates.add(state.step + 1, feed.metrics());
      ++state.step;
      // Rate-limited inside (one clock read per step): long episodes show progress too.
      progress.update(state.step, {{"episode", state.episode}, {"rolling_success", state.rolling_rate()}});
    }
  } bookkeeping(feed, state, updates, progress);
  EpisodeDriver driver(*env);
  AgentPolicy explore(*agent, ActMode::explore);
  EpisodeLimits limits;
  limits.stop = [] { return stop_level() >= 2; };
  // A checkpoint that could not be written (a full disk) leaves the previous one, and says so.
  auto checkpoint_now = [&] {
    const long previous = state.last_checkpoint;
    state.last_checkpoint = state.step;
    state.updates_window = updates.window_json();
    try {
      write_checkpoint(stage.dir, *agent, state, key);
    } catch (...) {
      state.last_checkpoint = previous;
      throw;
    }
  };
  bool hard_stop = false;
  bool in_episode = false;  // for the message: a fault during a step, or in the records after one
  // Whatever stops the loop on a fault (a NaN, a plugin that throws or writes out of its
  // buffers, a write that fails) is reported with where the run was and what is left of it:
  // the last checkpoint is never touched after it was written, so a fix and a rerun resume there.
  try {
    while (state.step < steps) {
      limits.max_steps = steps - state.step;
      in_episode = true;
      EpisodeEnd end = driver.run(explore, {seeds::train_episode(seed, state.episode), split, -1},
                                  {&feed, &bookkeeping}, limits);
      const StepResult& result = end.result;
      const double episode_return = end.episode_return;
      const long length = end.length;
      hard_stop = end.stopped;
      in_episode = false;
      if (!result.done()) break;  // the step budget (or a hard stop) cut the episode: not recorded
      ++state.episode;
      bool success = result.outcome == Outcome::success;
      state.recent.push_back(success ? 1 : 0);
      while (state.recent.size() > window) state.recent.pop_front();
      metrics.append(state.step, state.episode, episode_return, success, length, state.rolling_rate(),
                     to_string(result.outcome));
      state.recent_returns.push_back(episode_return);
      while (state.recent_returns.size() > kBestWindow) state.recent_returns.pop_front();
      if (state.episode > static_cast<long>(kBestWindow)) {
        double score = std::accumulate(state.recent_returns.begin(), state.recent_returns.end(), 0.0) /
                       static_cast<double>(state.recent_returns.size());
        if (state.best.is_null() || score >= state.best["score"].get<double>()) {
          state.best = {
              {"step", state.step}, {"episode", state.episode}, {"score", score}, {"window", kBestWindow}};
          write_best_policy(stage.dir, *agent, state.best);
        }
      }
      progress.update(state.step, {{"episode", state.episode}, {"rolling_success", state.rolling_rate()}});
      bool stopping = stop_level() >= 1;
      if (stopping || state.step - state.last_checkpoint >= checkpoint_every) checkpoint_now();
      // A stop asked for during the last episode finds the budget spent: finish, not interrupt.
      if (stopping && state.step < steps) {
        stage.log.info("train", "stopped at step " + std::to_string(state.step) + " after a checkpoint");
        return kStageInterrupted;
      }
    }
  } catch (const std::exception& e) {
    const fs::path checkpoint = fs::path(stage.dir) / "checkpoint";
    std::string kept = fs::exists(checkpoint / "state.json")
                           ? "the last good checkpoint, at step " + std::to_string(state.last_checkpoint) +
                                 " (" + checkpoint.string() + "), is kept"
                           : "no checkpoint had been written yet";
    const std::string where = in_episode ? "at step " + std::to_string(state.step + 1) + " (episode " +
                                               std::to_string(state.episode + 1) + ")"
                                         : "after step " + std::to_string(state.step) +
                                               " (the end of episode " + std::to_string(state.episode) + ")";
    throw std::runtime_error("train stopped " + where + ": " + e.what() + "; " + kept);
  }
  if (hard_stop) {
    stage.log.info(
        "train", "stopped at once; the last checkpoint is at step " + std::to_string(state.last_checkpoint));
    return kStageInterrupted;
  }
  checkpoint_now();
  progress.update(state.step, {{"episode", state.episode}, {"rolling_success", state.rolling_rate()}}, true);
  env->close();
  return kStageOk;
}

}  // namespace priorlab
