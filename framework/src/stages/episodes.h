// The host's episode observers (priorlab/episode.h runs the loop) and the per-episode records
// eval.json and `priorlab demos evaluate` write.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "core/json_util.h"
#include "priorlab/demo_file.h"
#include "priorlab/episode.h"

namespace priorlab {

// The controlled vehicle's dynamics per step (paper Fig. 5), for eval.json.
class DynamicsRecorder : public EpisodeObserver {
 public:
  void on_begin(const Environment&, const void*) override { series_.clear(); }
  void on_step(const Environment&, const StepView& step) override;
  // speed, accel, jerk, yaw_rate, curvature: one value per step with valid dynamics.
  const std::map<std::string, std::vector<double>>& series() const { return series_; }

 private:
  std::map<std::string, std::vector<double>> series_;
};

// A demonstration as it is driven: each observation acted on and its action, clamped to [-1, 1]
// and stored in the environment's raw units (the demonstration file's convention).
class DemoRecorder : public EpisodeObserver {
 public:
  explicit DemoRecorder(DemoEpisode& episode) : episode_(episode) {}
  void on_step(const Environment& env, const StepView& step) override;
  void on_end(const Environment&, const EpisodeEnd& end) override { episode_.length = end.length; }

 private:
  DemoEpisode& episode_;
};

// One episode of eval.json: index, flow, seed, outcome, success, return, length, duration_s.
json episode_record(int index, int flow, std::uint64_t seed, const EpisodeEnd& end, const EnvSpec& spec);

// eval.json's aggregate over a list of episode records (success, duration_s, outcome, return).
json summarise_episodes(const json& episodes);

}  // namespace priorlab
