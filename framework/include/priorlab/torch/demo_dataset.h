// The demonstrations as training data: the prior's training set (docs/reference/paper.md, Expert
// prior; paper Sec. III-B) and GAIL's expert samples, which the reference loads through the same
// function (docs/reference/paper.md, PPO and GAIL).
//
// Demonstrated actions are discrete (keyboard target speeds, lane-change requests), so a
// Gaussian fitted to them would collapse onto the grid. As in the reference code, N(0, noise^2)
// is added once to every raw action (raw units: m/s for the target speed, the lane-change value
// as stored), the result is clipped to the file's raw action bounds [action_low, action_high]
// (speed to [0, 10] m/s; the reference clipped speed only, here every dimension is clipped so
// that no target falls outside the agent's [-1, 1]), then mapped to [-1, 1].
//
// Whole demonstrations are held out (never single frames: neighbouring frames are near copies).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "priorlab/demo_file.h"

namespace priorlab {

struct DemoDataOptions {
  int demo_count = 0;             // first N demonstrations of the file; 0: all
  double heldout_fraction = 0.1;  // of the selected demonstrations, rounded, at least 1 when > 0
  double action_noise = 0.1;      // std of the noise added once, raw units
  std::uint64_t seed = 0;         // noise and choice of held-out demonstrations
};

struct DemoSplit {
  std::vector<unsigned char> obs;  // samples * obs_bytes, as the environment writes them
  std::vector<float> actions;      // samples * action_dim, normalised to [-1, 1]
  std::int64_t samples = 0;
  std::vector<int> demos;  // indices in the file
};

struct DemoData {
  DemoFileInfo info;
  DemoSplit train, heldout;
};

// Throws std::runtime_error with the file name for a file that cannot serve (too few
// demonstrations, no samples left to train on).
DemoData load_demo_data(const std::string& path, const DemoDataOptions& options);

// Raw action -> noised, clipped and normalised target (one dimension); exposed for tests.
float prepare_action(float raw, float noise, float low, float high);

}  // namespace priorlab
