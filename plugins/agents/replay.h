// Replay for off-policy agents: 20,000 transitions of 80x80x9 uint8 stacks without storing a
// frame twice. An observation is a stack of K frames along the channel axis (HWC, oldest first);
// the buffer keeps a ring of single frames, stored planar (c, H, W) so that concatenating a
// stack's K frames is already the networks' NCHW layout. Each transition keeps the ids of the K
// frames of s and of s'. Consecutive transitions share frames: s' of step t is s of step t+1,
// and s' adds only its newest frame to s. Whether a new observation really continues the last
// stack is checked (by comparing the frames), so an environment that does not stack frames, or a
// reset, just costs K fresh frames instead of a wrong answer. Vector observations are one frame.
//
// Timeouts are stored as truncations (bootstrapped), terminals as terminals; the host's
// Transition carries both flags. The prior's answer (mean, std) for s is cached per slot: it
// never changes for a stored state.
#pragma once

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include <torch/torch.h>

#include "priorlab/agent.h"

namespace priorlab::agents {

// Preallocated batch tensors; the gather writes into them, nothing else is allocated per batch.
struct ReplayBatch {
  // The stored bytes, which are the network input: float (B, d) vectors, uint8 (B, C, H, W)
  // images (the encoders read uint8 as value / 255).
  torch::Tensor obs, next_obs;
  torch::Tensor action;                 // (B, A)
  torch::Tensor reward;                 // (B)
  torch::Tensor terminated;             // (B) 1 for terminal transitions (no bootstrap)
  torch::Tensor truncated;              // (B) kept for diagnostics: truncations are bootstrapped
  torch::Tensor prior_mean, prior_std;  // (B, A) when the buffer caches prior answers
  std::vector<long> index;              // the sampled transitions (0 = oldest)
};

class ReplayBuffer {
 public:
  // frame_channels: channels per frame for image stacks (3 for RGB); vectors ignore it.
  ReplayBuffer(const EnvSpec& spec, long capacity, int frame_channels, bool cache_prior);

  long capacity() const { return capacity_; }
  long size() const { return head_ - tail_; }
  long added() const { return head_; }
  int frames_per_obs() const { return k_; }
  bool caches_prior() const { return cache_prior_; }
  // Frames written so far (tests: proves frames are shared).
  long frames_written() const { return next_frame_; }

  // Stores a transition; prior_mean/std (action_dim values each) are the prior's answer for obs.
  void add(const Transition& t, const float* prior_mean = nullptr, const float* prior_std = nullptr);

  ReplayBatch make_batch(int batch_size) const;
  // Uniform sample (with replacement) into the batch; converts to the network input.
  void sample(std::mt19937_64& rng, ReplayBatch& batch) const;
  // The same into rows [begin, begin + count) of the batch, their indices into batch.index
  // there (RLPD's symmetric sampling fills one batch from two buffers).
  void sample_rows(std::mt19937_64& rng, ReplayBatch& batch, long begin, long count) const;
  void gather(const std::vector<long>& index, ReplayBatch& batch, long begin = 0) const;

  // Transition i (0 = oldest stored) as the environment wrote it (tests, uncached priors).
  void observation(long i, bool next, void* out) const;
  float reward(long i) const { return reward_[slot(i)]; }
  bool terminated(long i) const { return flags_[slot(i)] & 1; }
  bool truncated(long i) const { return flags_[slot(i)] & 2; }
  const float* action(long i) const { return &action_[slot(i) * action_dim_]; }

  // One binary file: header, per-transition arrays, then the live frames as one blob.
  void save(const std::string& file) const;
  void load(const std::string& file);

 private:
  long slot(long i) const { return (tail_ + i) % capacity_; }
  std::int64_t write_frame(const unsigned char* obs, int k);  // frame k of an observation
  void extract_frame(const unsigned char* obs, int k, unsigned char* out) const;
  bool frame_equals(std::int64_t id, const unsigned char* obs, int k) const;
  const unsigned char* frame(std::int64_t id) const {
    return &frames_[(id % frame_capacity_) * frame_bytes_];
  }
  void join(const std::int64_t* ids, unsigned char* out) const;  // network layout
  void to_env_layout(const std::int64_t* ids, unsigned char* out) const;

  EnvSpec spec_;
  long capacity_;
  bool image_, cache_prior_;
  int k_ = 1, frame_channels_ = 1, action_dim_;
  std::int64_t h_ = 1, w_ = 1;
  std::size_t frame_bytes_, obs_bytes_;
  long frame_capacity_;

  std::vector<unsigned char> frames_;
  std::int64_t next_frame_ = 0;
  std::vector<std::int64_t> ids_;  // capacity * 2K: s then s'
  std::vector<float> action_, reward_, prior_mean_, prior_std_;
  std::vector<std::uint8_t> flags_;
  long head_ = 0, tail_ = 0;           // absolute transition counters
  std::vector<std::int64_t> current_;  // ids of the last s' (the next s) while an episode runs
  bool have_current_ = false;
  mutable std::vector<unsigned char> scratch_;
};

}  // namespace priorlab::agents
