// Driving with a demonstrator: collecting demonstration files and measuring how well a
// demonstrator does. Shared by the demos stage and `priorlab demos collect|evaluate`.
#pragma once

#include <string>

#include "core/json_util.h"
#include "priorlab/abi.h"
#include "priorlab/demonstrator.h"
#include "priorlab/environment.h"

namespace priorlab {

class ProgressFile;

struct CollectOptions {
  int count = 40;           // successful episodes to keep
  long max_attempts = 400;  // give up after this many episodes
  std::uint64_t seed = 0;
  Split split = Split::train;
  bool keep_all = false;  // keep every finished episode, not only successful ones
};

// Drives episodes on the split's flows in turn (flow = attempt mod flows), keeps the successful
// ones in the HDF5 file as they finish, and continues an interrupted file. Returns
// {"episodes", "attempts", "success_rate"}; stops early (not an error) on a stop request.
// With `trace`, every kept episode's steps go into it as well, labelled with the episode's index
// in the file (stages/scene_trace.h).
class SceneTrace;
json collect_demonstrations(Environment& env, Demonstrator& demonstrator, const std::string& name,
                            const std::string& file, const CollectOptions& options, Log* log,
                            ProgressFile* progress, SceneTrace* trace = nullptr);

// One episode per flow of the split (or `episodes` episodes when the split has no flows):
// {"episodes": [...], "aggregate": {...}} as in eval.json.
// With `trace`, every step goes into it as well (stages/scene_trace.h).
json evaluate_demonstrator(Environment& env, Demonstrator& demonstrator, Split split, int episodes,
                           std::uint64_t seed, SceneTrace* trace = nullptr);

}  // namespace priorlab
