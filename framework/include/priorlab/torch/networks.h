// The paper's networks (docs/reference/paper.md, Networks; paper Sec. V-D, Fig. 3). Every network
// owns its encoder: nothing is shared between the policy, the critics and the prior.
//
// Encoder for 80x80x9 bird's-eye stacks (float NCHW in [0, 1], or uint8 NCHW read as / 255):
//   conv 16 k3 s3 -> conv 64 k3 s2 -> conv 128 k3 s2 -> conv 256 k3 s2, ReLU, valid padding
//   (80 -> 26 -> 12 -> 5 -> 2), global average pooling -> 256 features.
// Encoder for vector observations (pendulum): 256 ReLU -> 256 ReLU.
// Policy head: 128 ReLU -> 32 ReLU -> mean (linear) and a scale output:
//   plain Gaussian (expert priors, BC, the paper's agents): std = softplus(.)
//   squashed (SAC, PPO, GAIL): log_std clipped to [-20, 2], actions tanh(u).
// Q network: 256 features ++ (action -> 64 ReLU) -> 128 ReLU -> 32 ReLU -> 1.
// V network: 256 features -> 128 ReLU -> 32 ReLU -> 1.
// Discriminator: the Q network's shape with a sigmoid output.
// Critics with layer_norm (RLPD's LayerNorm critics, Ball et al. 2023): each hidden Linear of the
// Q and V heads is followed by a LayerNorm (learned scale and shift) before its ReLU; the
// encoder is unchanged. Off by default, and then the modules and their initialisation are
// exactly those without it.
#pragma once

#include <cstdint>
#include <vector>

#include <torch/torch.h>

#include "priorlab/torch/onednn_encoder.h"

namespace priorlab::nn {

// Observation layout as the environment writes it.
struct ObsLayout {
  std::vector<std::int64_t> shape;  // HWC for images
  bool image = false;               // uint8 HWC stack -> conv encoder
  std::int64_t features() const;    // flattened size for vectors
};

class EncoderImpl : public torch::nn::Module {
 public:
  explicit EncoderImpl(const ObsLayout& layout);
  // Images: float NCHW in [0, 1], or uint8 NCHW read as value / 255 (the replay's batches).
  // Vectors: float (N, d).
  torch::Tensor forward(const torch::Tensor& x);
  static constexpr std::int64_t kFeatures = 256;
  // The image encoder's matmul arithmetic (fp32 by default); bf16 needs require_bf16's conditions
  // when it runs, and a vector encoder has no bf16 path (throws).
  void set_precision(Precision precision);
  Precision precision() const { return precision_; }

 private:
  bool image_;
  Precision precision_ = Precision::fp32;
  torch::nn::Conv2d c1_{nullptr}, c2_{nullptr}, c3_{nullptr}, c4_{nullptr};
  torch::nn::Linear l1_{nullptr}, l2_{nullptr};
};
TORCH_MODULE(Encoder);

// Sets the precision of every encoder inside `module` (a network, or a module holding networks).
void set_encoder_precision(torch::nn::Module& module, Precision precision);

struct GaussianOut {
  torch::Tensor mean;  // (N, A)
  torch::Tensor std;   // (N, A), > 0
  torch::Tensor log_std;
};

class GaussianPolicyImpl : public torch::nn::Module {
 public:
  GaussianPolicyImpl(const ObsLayout& layout, std::int64_t action_dim, bool squashed);
  GaussianOut forward(const torch::Tensor& obs);
  // forward() in two parts: the encoder's features, and the heads on them.
  torch::Tensor encode(const torch::Tensor& obs);
  GaussianOut head(const torch::Tensor& features);
  bool squashed() const { return squashed_; }

 private:
  bool squashed_;
  Encoder encoder_{nullptr};
  torch::nn::Linear h1_{nullptr}, h2_{nullptr}, mean_{nullptr}, scale_{nullptr};
};
TORCH_MODULE(GaussianPolicy);

class QNetworkImpl : public torch::nn::Module {
 public:
  QNetworkImpl(const ObsLayout& layout, std::int64_t action_dim, bool sigmoid = false,
               bool layer_norm = false);
  torch::Tensor forward(const torch::Tensor& obs, const torch::Tensor& action);
  // With the encoder's features already computed: one encoder pass serves several actions.
  torch::Tensor encode(const torch::Tensor& obs);
  torch::Tensor head(const torch::Tensor& features, const torch::Tensor& action);

 private:
  bool sigmoid_;
  Encoder encoder_{nullptr};
  torch::nn::Linear a1_{nullptr}, h1_{nullptr}, h2_{nullptr}, out_{nullptr};
  torch::nn::LayerNorm n_a1_{nullptr}, n_h1_{nullptr}, n_h2_{nullptr};  // layer_norm only
};
TORCH_MODULE(QNetwork);

class VNetworkImpl : public torch::nn::Module {
 public:
  explicit VNetworkImpl(const ObsLayout& layout, bool layer_norm = false);
  torch::Tensor forward(const torch::Tensor& obs);
  torch::Tensor encode(const torch::Tensor& obs);
  torch::Tensor head(const torch::Tensor& features);

 private:
  Encoder encoder_{nullptr};
  torch::nn::Linear h1_{nullptr}, h2_{nullptr}, out_{nullptr};
  torch::nn::LayerNorm n_h1_{nullptr}, n_h2_{nullptr};  // layer_norm only
};
TORCH_MODULE(VNetwork);

// Copies parameters and buffers (hard update) or blends them: target = tau * source +
// (1 - tau) * target (Polyak).
void polyak_update(torch::nn::Module& target, const torch::nn::Module& source, double tau);

}  // namespace priorlab::nn
