#include "replay.h"

#include <cstring>
#include <fstream>
#include <stdexcept>

#include "priorlab/files.h"

namespace priorlab::agents {

namespace {
constexpr std::uint32_t kReplayMagic = 0x52504c31;  // "RPL1"
constexpr std::uint32_t kReplayVersion = 1;
}  // namespace

ReplayBuffer::ReplayBuffer(const EnvSpec& spec, long capacity, int frame_channels, bool cache_prior)
    : spec_(spec), capacity_(capacity), cache_prior_(cache_prior), action_dim_(spec.action_dim) {
  if (capacity_ < 1) throw std::invalid_argument("replay capacity must be positive");
  image_ = spec.obs_dtype == DType::uint8 && spec.obs_shape.size() == 3;
  obs_bytes_ = spec.obs_bytes();
  if (image_) {
    h_ = spec.obs_shape[0];
    w_ = spec.obs_shape[1];
    const int channels = static_cast<int>(spec.obs_shape[2]);
    frame_channels_ = frame_channels > 0 && channels % frame_channels == 0 ? frame_channels : channels;
    k_ = channels / frame_channels_;
    frame_bytes_ = static_cast<std::size_t>(h_ * w_ * frame_channels_);
  } else {
    k_ = 1;
    frame_bytes_ = obs_bytes_;
  }
  // Every transition adds one frame, a fresh stack K; the margin covers the resets.
  frame_capacity_ = capacity_ + capacity_ / 8 + 4 * k_;
  frames_.resize(static_cast<std::size_t>(frame_capacity_) * frame_bytes_);
  ids_.resize(static_cast<std::size_t>(capacity_) * 2 * k_);
  action_.resize(static_cast<std::size_t>(capacity_) * action_dim_);
  reward_.resize(capacity_);
  flags_.resize(capacity_);
  if (cache_prior_) {
    prior_mean_.resize(static_cast<std::size_t>(capacity_) * action_dim_);
    prior_std_.resize(prior_mean_.size());
  }
  current_.resize(k_);
  scratch_.resize(frame_bytes_);
}

void ReplayBuffer::extract_frame(const unsigned char* obs, int k, unsigned char* out) const {
  if (!image_) {
    std::memcpy(out, obs, frame_bytes_);
    return;
  }
  // HWC stack -> planar (c, H, W) frame k.
  const std::int64_t channels = static_cast<std::int64_t>(k_) * frame_channels_, pixels = h_ * w_;
  const unsigned char* src = obs + static_cast<std::int64_t>(k) * frame_channels_;
  for (int c = 0; c < frame_channels_; ++c) {
    unsigned char* dst = out + c * pixels;
    const unsigned char* s = src + c;
    for (std::int64_t p = 0; p < pixels; ++p) dst[p] = s[p * channels];
  }
}

std::int64_t ReplayBuffer::write_frame(const unsigned char* obs, int k) {
  const std::int64_t id = next_frame_++;
  // The frame slot being reused held frame id - F: drop the transitions that still read it.
  const std::int64_t evicted = id - frame_capacity_;
  while (tail_ < head_ && ids_[static_cast<std::size_t>(tail_ % capacity_) * 2 * k_] <= evicted) ++tail_;
  extract_frame(obs, k, &frames_[(id % frame_capacity_) * frame_bytes_]);
  return id;
}

bool ReplayBuffer::frame_equals(std::int64_t id, const unsigned char* obs, int k) const {
  extract_frame(obs, k, scratch_.data());
  return std::memcmp(scratch_.data(), frame(id), frame_bytes_) == 0;
}

void ReplayBuffer::add(const Transition& t, const float* prior_mean, const float* prior_std) {
  const auto* obs = static_cast<const unsigned char*>(t.obs);
  const auto* next = static_cast<const unsigned char*>(t.next_obs);
  std::vector<std::int64_t> s(k_), s2(k_);
  bool continues = have_current_ && !t.episode_start;
  for (int k = 0; continues && k < k_; ++k) continues = frame_equals(current_[k], obs, k);
  if (continues) {
    s = current_;
  } else {
    for (int k = 0; k < k_; ++k) s[k] = write_frame(obs, k);
  }
  // s' shifts s by one frame when the environment stacks frames; otherwise it is a fresh stack.
  bool shifted = k_ > 1;
  for (int k = 0; shifted && k + 1 < k_; ++k) shifted = frame_equals(s[k + 1], next, k);
  if (shifted) {
    for (int k = 0; k + 1 < k_; ++k) s2[k] = s[k + 1];
    s2[k_ - 1] = write_frame(next, k_ - 1);
  } else {
    for (int k = 0; k < k_; ++k) s2[k] = write_frame(next, k);
  }
  // A frame written just now may have evicted s's oldest frames only if the ring were smaller
  // than 2K frames beyond the capacity, which the margin rules out.
  if (head_ - tail_ == capacity_) ++tail_;
  const std::size_t at = static_cast<std::size_t>(head_ % capacity_);
  std::copy(s.begin(), s.end(), &ids_[at * 2 * k_]);
  std::copy(s2.begin(), s2.end(), &ids_[at * 2 * k_ + k_]);
  std::copy(t.action, t.action + action_dim_, &action_[at * action_dim_]);
  reward_[at] = static_cast<float>(t.reward);
  flags_[at] = static_cast<std::uint8_t>((t.terminated ? 1 : 0) | (t.truncated ? 2 : 0));
  if (cache_prior_) {
    if (!prior_mean || !prior_std) throw std::logic_error("replay caches prior answers but none were given");
    std::copy(prior_mean, prior_mean + action_dim_, &prior_mean_[at * action_dim_]);
    std::copy(prior_std, prior_std + action_dim_, &prior_std_[at * action_dim_]);
  }
  ++head_;
  current_ = s2;
  have_current_ = !(t.terminated || t.truncated);
}

void ReplayBuffer::join(const std::int64_t* ids, unsigned char* out) const {
  for (int k = 0; k < k_; ++k) std::memcpy(out + k * frame_bytes_, frame(ids[k]), frame_bytes_);
}

void ReplayBuffer::to_env_layout(const std::int64_t* ids, unsigned char* out) const {
  if (!image_) {
    std::memcpy(out, frame(ids[0]), frame_bytes_);
    return;
  }
  const std::int64_t channels = static_cast<std::int64_t>(k_) * frame_channels_, pixels = h_ * w_;
  for (int k = 0; k < k_; ++k) {
    const unsigned char* f = frame(ids[k]);
    for (int c = 0; c < frame_channels_; ++c)
      for (std::int64_t p = 0; p < pixels; ++p)
        out[p * channels + k * frame_channels_ + c] = f[c * pixels + p];
  }
}

void ReplayBuffer::observation(long i, bool next, void* out) const {
  if (i < 0 || i >= size()) throw std::out_of_range("replay index out of range");
  to_env_layout(&ids_[static_cast<std::size_t>(slot(i)) * 2 * k_ + (next ? k_ : 0)],
                static_cast<unsigned char*>(out));
}

ReplayBatch ReplayBuffer::make_batch(int batch_size) const {
  ReplayBatch b;
  auto f32 = torch::TensorOptions().dtype(torch::kFloat32);
  const std::int64_t n = batch_size;
  if (image_) {
    // The stored bytes, NCHW: a stack's K planar frames one after the other, copied as they are.
    // The encoders read uint8 as value / 255 (priorlab/torch/networks.h); converting here would write
    // a batch's frames again as floats, which the first layer then reads back.
    const std::int64_t c = static_cast<std::int64_t>(k_) * frame_channels_;
    b.obs = torch::empty({n, c, h_, w_}, torch::TensorOptions().dtype(torch::kUInt8));
  } else {
    const std::int64_t d = static_cast<std::int64_t>(obs_bytes_ / sizeof(float));
    b.obs = torch::empty({n, d}, f32);
  }
  b.next_obs = torch::empty_like(b.obs);
  b.action = torch::empty({n, action_dim_}, f32);
  b.reward = torch::empty({n}, f32);
  b.terminated = torch::empty({n}, f32);
  b.truncated = torch::empty({n}, f32);
  if (cache_prior_) {
    b.prior_mean = torch::empty({n, action_dim_}, f32);
    b.prior_std = torch::empty({n, action_dim_}, f32);
  }
  b.index.resize(batch_size);
  return b;
}

void ReplayBuffer::sample(std::mt19937_64& rng, ReplayBatch& batch) const {
  sample_rows(rng, batch, 0, static_cast<long>(batch.index.size()));
}

void ReplayBuffer::sample_rows(std::mt19937_64& rng, ReplayBatch& batch, long begin, long count) const {
  if (size() == 0) throw std::logic_error("sampling an empty replay");
  std::uniform_int_distribution<long> pick(0, size() - 1);
  std::vector<long> index(static_cast<std::size_t>(count));
  for (auto& i : index) i = pick(rng);
  std::copy(index.begin(), index.end(), batch.index.begin() + begin);
  gather(index, batch, begin);
}

void ReplayBuffer::gather(const std::vector<long>& index, ReplayBatch& batch, long begin) const {
  const std::size_t stack = frame_bytes_ * k_;
  auto* obs = static_cast<unsigned char*>(batch.obs.data_ptr());
  auto* next = static_cast<unsigned char*>(batch.next_obs.data_ptr());
  float* action = batch.action.data_ptr<float>();
  float* reward = batch.reward.data_ptr<float>();
  float* term = batch.terminated.data_ptr<float>();
  float* trunc = batch.truncated.data_ptr<float>();
  for (std::size_t i = 0; i < index.size(); ++i) {
    const auto j = static_cast<std::size_t>(begin) + i;  // the batch row
    const long at = slot(index[i]);
    const std::int64_t* ids = &ids_[static_cast<std::size_t>(at) * 2 * k_];
    join(ids, obs + j * stack);
    join(ids + k_, next + j * stack);
    std::memcpy(action + j * action_dim_, &action_[at * action_dim_], sizeof(float) * action_dim_);
    reward[j] = reward_[at];
    term[j] = (flags_[at] & 1) ? 1.0f : 0.0f;
    trunc[j] = (flags_[at] & 2) ? 1.0f : 0.0f;
    if (cache_prior_) {
      std::memcpy(batch.prior_mean.data_ptr<float>() + j * action_dim_, &prior_mean_[at * action_dim_],
                  sizeof(float) * action_dim_);
      std::memcpy(batch.prior_std.data_ptr<float>() + j * action_dim_, &prior_std_[at * action_dim_],
                  sizeof(float) * action_dim_);
    }
  }
}

namespace {
template <class T>
void write_vec(priorlab::files::OutputFile& out, const std::vector<T>& v) {
  out.write(v.data(), v.size() * sizeof(T));
}
template <class T>
void read_vec(std::ifstream& in, std::vector<T>& v) {
  in.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(v.size() * sizeof(T)));
}
template <class T>
void write_pod(priorlab::files::OutputFile& out, const T& v) {
  out.write(&v, sizeof(T));
}
template <class T>
void read_pod(std::ifstream& in, T& v) {
  in.read(reinterpret_cast<char*>(&v), sizeof(T));
}
}  // namespace

void ReplayBuffer::save(const std::string& file) const {
  // Whole or not at all, and a refused write names the file and the reason (priorlab/files.h).
  priorlab::files::OutputFile out(file);
  write_pod(out, kReplayMagic);
  write_pod(out, kReplayVersion);
  const std::int64_t header[] = {capacity_,
                                 k_,
                                 static_cast<std::int64_t>(frame_bytes_),
                                 action_dim_,
                                 cache_prior_ ? 1 : 0,
                                 frame_capacity_,
                                 next_frame_,
                                 head_,
                                 tail_,
                                 have_current_ ? 1 : 0};
  for (auto v : header) write_pod(out, v);
  write_vec(out, current_);
  write_vec(out, ids_);
  write_vec(out, action_);
  write_vec(out, reward_);
  write_vec(out, flags_);
  write_vec(out, prior_mean_);
  write_vec(out, prior_std_);
  // The frames in use, in one write (the ring is written as stored; unused slots are skipped).
  const std::int64_t live = std::min<std::int64_t>(next_frame_, frame_capacity_);
  out.write(frames_.data(), static_cast<std::size_t>(live) * frame_bytes_);
  out.commit();
}

void ReplayBuffer::load(const std::string& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw std::runtime_error(file + ": missing from the checkpoint");
  std::uint32_t magic = 0, version = 0;
  read_pod(in, magic);
  read_pod(in, version);
  if (magic != kReplayMagic || version != kReplayVersion)
    throw std::runtime_error(file + ": not a replay file of this version");
  std::int64_t header[10];
  for (auto& v : header) read_pod(in, v);
  if (header[0] != capacity_ || header[1] != k_ || header[2] != static_cast<std::int64_t>(frame_bytes_) ||
      header[3] != action_dim_ || header[4] != (cache_prior_ ? 1 : 0) || header[5] != frame_capacity_)
    throw std::runtime_error(file +
                             ": replay saved with another layout (capacity, frames or prior caching differ)");
  next_frame_ = header[6];
  head_ = header[7];
  tail_ = header[8];
  have_current_ = header[9] != 0;
  read_vec(in, current_);
  read_vec(in, ids_);
  read_vec(in, action_);
  read_vec(in, reward_);
  read_vec(in, flags_);
  read_vec(in, prior_mean_);
  read_vec(in, prior_std_);
  const std::int64_t live = std::min<std::int64_t>(next_frame_, frame_capacity_);
  in.read(reinterpret_cast<char*>(frames_.data()), static_cast<std::streamsize>(live * frame_bytes_));
  if (!in) throw std::runtime_error(file + ": truncated");
}

}  // namespace priorlab::agents
