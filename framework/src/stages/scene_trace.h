// A step-by-step trace of what a driver faced and what it commanded, for the analyses of where
// trained policies fail (results/paper/notes.md: the roundabout's collisions are all into a
// vehicle ahead). `priorlab demos evaluate --scene-trace FILE` writes it for any demonstrator,
// the trained_policy one included, on the same flows and traffic for each.
#pragma once

#include <cstdio>
#include <limits>
#include <string>

#include "priorlab/episode.h"

namespace priorlab {

// The nearest vehicle ahead on the ego's path (the scene's "ego_path" list), measured as the
// scripted drivers measure it: every other vehicle projected onto the path, kept when it lies
// within `lane_tolerance` m of the ego's own offset (the ego's lane, on a ring as on a straight
// road), moves roughly along the path (or stands), and is at most `horizon` m ahead of the ego's
// front. gap is from the ego's front to its rear (negative when they overlap); speed is its
// speed along the path; closing = ego speed - speed (positive when the gap shrinks).
struct LeaderAhead {
  bool found = false;
  std::string id;
  double gap_m = std::numeric_limits<double>::infinity();
  double speed_mps = 0, closing_mps = 0;
};
inline constexpr double kLeaderLaneTolerance = 1.6, kLeaderHorizon = 80.0;  // the scripted drivers'
LeaderAhead leader_ahead(const Scene& scene, double lane_tolerance = kLeaderLaneTolerance,
                         double horizon = kLeaderHorizon);

// Where along the ego's path it is, by the scene's facts: "approach" before the yield line,
// "entry" from it to the merge point, "ring" to the ring's exit (the roundabout), "after" past
// the merge (or the exit); "" when the environment publishes none of them.
std::string place_on_path(const Scene& scene, double s);

// The EpisodeObserver that writes the trace as CSV, one row per step: the state the command was
// given in (time, arc length, place, speed, the leader then) and the command (the scene's
// "target_speed" fact after the step), and the step's outcome. The header is written once.
class SceneTrace : public EpisodeObserver {
 public:
  explicit SceneTrace(const std::string& file);  // UserError when it cannot be written
  ~SceneTrace() override;
  SceneTrace(const SceneTrace&) = delete;
  SceneTrace& operator=(const SceneTrace&) = delete;
  // The episode's labels for the rows that follow; its rows are held until finish() says whether
  // the episode is kept (written) or not (dropped: a demonstration file's discarded attempt).
  void episode(int index, int flow) { index_ = index, flow_ = flow, rows_.clear(); }
  void finish(bool kept);
  void on_begin(const Environment& env, const void* obs) override;
  void on_step(const Environment& env, const StepView& step) override;

 private:
  struct Before {
    double time = 0, s = 0, speed = 0;
    std::string place;
    LeaderAhead leader;
  };
  static Before read(const Scene& scene);
  std::string file_;
  std::FILE* out_ = nullptr;
  int index_ = 0, flow_ = -1;
  std::string rows_;
  Before before_;
};

}  // namespace priorlab
