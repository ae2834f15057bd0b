// Demonstration files: HDF5 in the layout of robomimic and D4RL, readable by h5py.
//   /data                      attrs: format_version, env, obs_dtype, obs_shape, action_names,
//                                     action_low, action_high, demonstrator, style, attempts
//   /data/demo_N/obs           (T, *obs_shape) uint8 or float32, the observation acted on
//   /data/demo_N/actions       (T, action_dim) float32 in raw units (e.g. m/s)
//   /data/demo_N/rewards       (T) float32, each step's reward as the environment gave it
//   /data/demo_N/dones         (T) uint8, 1 where the step ended the episode in a terminal state
//                              (success, collision, off-road; a timeout is not one): robomimic's
//                              names, so offline-RL tools and RLPD read them
//   /data/demo_N               attrs: scenario, style, flow, seed, length, success
// Format 1 files (before 2026-12-24) have no rewards or dones: the reader recomputes them from
// the sparse reward and the episode's recorded outcome (+1 and done on the last step of a
// success, 0 everywhere else: a failure's cause was not recorded) and says so
// (DemoEpisode::rewards_recomputed). A format 2 episode written without rewards reads the same way.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "priorlab/environment.h"

namespace priorlab {

inline constexpr int kDemoFormatVersion = 2;
inline constexpr int kOldestDemoFormatVersion = 1;  // still read

struct DemoEpisode {
  std::string scenario, style;
  int flow = -1;
  std::uint64_t seed = 0;
  bool success = false;
  std::vector<unsigned char> obs;  // length * obs_bytes
  std::vector<float> actions;      // length * action_dim, raw units
  // length entries each, or both empty (the writer then stores none, and the reader recomputes).
  std::vector<float> rewards;
  std::vector<std::uint8_t> dones;
  bool rewards_recomputed = false;  // read: not in the file, recomputed as the header says
  long length = 0;
};

// The rewards and dones a file without them reads as: the sparse reward of the episode's
// recorded outcome (+1 and done on the last step of a success, else 0 and not done).
void recompute_sparse_rewards(DemoEpisode& episode);

struct DemoFileInfo {
  int format_version = 0;
  std::string env, demonstrator, style;
  DType obs_dtype = DType::uint8;
  std::vector<std::int64_t> obs_shape;
  std::vector<float> action_low, action_high;
  std::vector<std::string> action_names;
  long attempts = 0;
  int episodes = 0;
  std::size_t obs_bytes() const;
  int action_dim() const { return static_cast<int>(action_low.size()); }
};

class DemoWriter {
 public:
  // Creates the file, or reopens one written by an interrupted collection to append to it.
  DemoWriter(const std::string& path, const EnvSpec& spec, const std::string& demonstrator,
             const std::string& style);
  ~DemoWriter();
  int episodes() const { return episodes_; }
  long attempts() const { return attempts_; }
  // Writes the episode and flushes it to disk.
  void add(const DemoEpisode& episode);
  void set_attempts(long attempts);
  // Closes the file; HDF5 writes what it still holds here, so a refused write throws UserError
  // (and removes the partial file) as add() does. The destructor closes an unclosed writer
  // quietly: it runs on the way out of an error already being reported.
  void close();

 private:
  void write_episode(const DemoEpisode& episode);
  struct Impl;
  std::unique_ptr<Impl> impl_;
  EnvSpec spec_;
  int episodes_ = 0;
  long attempts_ = 0;
};

class DemoReader {
 public:
  // Throws UserError (priorlab/user_error.h) "FILE: reason" for a missing, truncated or foreign file.
  explicit DemoReader(const std::string& path);
  ~DemoReader();
  const DemoFileInfo& info() const { return info_; }
  DemoEpisode episode(int index) const;  // demo_<index>
  // Only the attributes and the length, without reading the frames.
  DemoEpisode episode_header(int index) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::string path_;
  DemoFileInfo info_;
};

// `priorlab demos inspect`: counts, lengths and per-dimension action histograms.
nlohmann::json inspect_demos(const std::string& path);
std::string format_demo_summary(const nlohmann::json& summary);

// Raw units -> [-1, 1] with the file's action bounds (identity when the bounds are [-1, 1]).
float normalise_action(float raw, float low, float high);
float raw_action(float normalised, float low, float high);

}  // namespace priorlab
