#include "priorlab/torch/networks.h"

#include <stdexcept>

namespace priorlab::nn {

std::int64_t ObsLayout::features() const {
  std::int64_t n = 1;
  for (auto d : shape) n *= d;
  return n;
}

EncoderImpl::EncoderImpl(const ObsLayout& layout) : image_(layout.image) {
  if (image_) {
    const std::int64_t channels = layout.shape.at(2);
    c1_ = register_module("conv1", torch::nn::Conv2d(torch::nn::Conv2dOptions(channels, 16, 3).stride(3)));
    c2_ = register_module("conv2", torch::nn::Conv2d(torch::nn::Conv2dOptions(16, 64, 3).stride(2)));
    c3_ = register_module("conv3", torch::nn::Conv2d(torch::nn::Conv2dOptions(64, 128, 3).stride(2)));
    c4_ = register_module("conv4", torch::nn::Conv2d(torch::nn::Conv2dOptions(128, kFeatures, 3).stride(2)));
  } else {
    l1_ = register_module("fc1", torch::nn::Linear(layout.features(), kFeatures));
    l2_ = register_module("fc2", torch::nn::Linear(kFeatures, kFeatures));
  }
}

namespace {
std::int64_t stride(const torch::nn::Conv2d& conv) { return (*conv->options.stride())[0]; }
}  // namespace

void EncoderImpl::set_precision(Precision precision) {
  if (precision == Precision::bf16 && !image_)
    throw std::runtime_error(
        "encoder precision bf16: only image encoders have a bf16 path (these observations are vectors)");
  precision_ = precision;
}

void set_encoder_precision(torch::nn::Module& module, Precision precision) {
  for (const auto& m : module.modules())
    if (auto encoder = std::dynamic_pointer_cast<EncoderImpl>(m)) encoder->set_precision(precision);
}

torch::Tensor EncoderImpl::forward(const torch::Tensor& x) {
  if (!image_) return torch::relu(l2_(torch::relu(l1_(x))));
  const bool bytes = x.scalar_type() == torch::kUInt8;
  const bool onednn = x.device().is_cpu() && (bytes || x.scalar_type() == torch::kFloat) &&
                      !x.requires_grad() && encoder_backend() == EncoderBackend::onednn;
  // bf16 is the oneDNN path's alone: silently running fp32 instead would misreport what ran.
  TORCH_CHECK(
      onednn || precision_ == Precision::fp32,
      "encoder precision bf16 needs the onednn backend on the CPU with a float or uint8 input that needs no "
      "gradient");
  if (onednn)
    return onednn_conv_encoder(
        x, {c1_->weight, c1_->bias, c2_->weight, c2_->bias, c3_->weight, c3_->bias, c4_->weight, c4_->bias},
        {stride(c1_), stride(c2_), stride(c3_), stride(c4_)}, precision_);
  // uint8 as value / 255, as observations_to_tensor converts.
  // Bytes in channels-last memory (observations_to_tensor) become NCHW floats, as they always were.
  auto h = torch::relu(c1_(bytes ? x.to(c1_->weight.scalar_type()).contiguous().div_(255.0) : x));
  h = torch::relu(c2_(h));
  h = torch::relu(c3_(h));
  h = torch::relu(c4_(h));
  return h.mean({2, 3});  // global average pooling
}

GaussianPolicyImpl::GaussianPolicyImpl(const ObsLayout& layout, std::int64_t action_dim, bool squashed)
    : squashed_(squashed) {
  encoder_ = register_module("encoder", Encoder(layout));
  h1_ = register_module("fc1", torch::nn::Linear(EncoderImpl::kFeatures, 128));
  h2_ = register_module("fc2", torch::nn::Linear(128, 32));
  mean_ = register_module("mean", torch::nn::Linear(32, action_dim));
  scale_ = register_module("scale", torch::nn::Linear(32, action_dim));
}

GaussianOut GaussianPolicyImpl::forward(const torch::Tensor& obs) { return head(encode(obs)); }

torch::Tensor GaussianPolicyImpl::encode(const torch::Tensor& obs) { return encoder_(obs); }

GaussianOut GaussianPolicyImpl::head(const torch::Tensor& features) {
  auto h = torch::relu(h2_(torch::relu(h1_(features))));
  GaussianOut out;
  out.mean = mean_(h);
  if (squashed_) {
    out.log_std = torch::clamp(scale_(h), -20.0, 2.0);
    out.std = torch::exp(out.log_std);
  } else {
    out.std = torch::nn::functional::softplus(scale_(h));
    out.log_std = torch::log(out.std);
  }
  return out;
}

namespace {
// relu(l(x)), or relu(norm(l(x))) where the critic has its LayerNorms.
torch::Tensor hidden(torch::nn::Linear& l, torch::nn::LayerNorm& norm, const torch::Tensor& x) {
  return torch::relu(norm ? norm(l(x)) : l(x));
}
torch::nn::LayerNorm layer_norm_of(std::int64_t width) {
  return torch::nn::LayerNorm(torch::nn::LayerNormOptions({width}));
}
}  // namespace

QNetworkImpl::QNetworkImpl(const ObsLayout& layout, std::int64_t action_dim, bool sigmoid, bool layer_norm)
    : sigmoid_(sigmoid) {
  encoder_ = register_module("encoder", Encoder(layout));
  a1_ = register_module("action", torch::nn::Linear(action_dim, 64));
  h1_ = register_module("fc1", torch::nn::Linear(EncoderImpl::kFeatures + 64, 128));
  h2_ = register_module("fc2", torch::nn::Linear(128, 32));
  out_ = register_module("out", torch::nn::Linear(32, 1));
  if (layer_norm) {  // after the Linears: their initial draws are those without LayerNorm
    n_a1_ = register_module("action_norm", layer_norm_of(64));
    n_h1_ = register_module("fc1_norm", layer_norm_of(128));
    n_h2_ = register_module("fc2_norm", layer_norm_of(32));
  }
}

torch::Tensor QNetworkImpl::encode(const torch::Tensor& obs) { return encoder_(obs); }

torch::Tensor QNetworkImpl::head(const torch::Tensor& features, const torch::Tensor& action) {
  auto h = torch::cat({features, hidden(a1_, n_a1_, action)}, 1);
  h = hidden(h2_, n_h2_, hidden(h1_, n_h1_, h));
  auto q = out_(h).squeeze(1);
  return sigmoid_ ? torch::sigmoid(q) : q;
}

torch::Tensor QNetworkImpl::forward(const torch::Tensor& obs, const torch::Tensor& action) {
  return head(encode(obs), action);
}

VNetworkImpl::VNetworkImpl(const ObsLayout& layout, bool layer_norm) {
  encoder_ = register_module("encoder", Encoder(layout));
  h1_ = register_module("fc1", torch::nn::Linear(EncoderImpl::kFeatures, 128));
  h2_ = register_module("fc2", torch::nn::Linear(128, 32));
  out_ = register_module("out", torch::nn::Linear(32, 1));
  if (layer_norm) {
    n_h1_ = register_module("fc1_norm", layer_norm_of(128));
    n_h2_ = register_module("fc2_norm", layer_norm_of(32));
  }
}

torch::Tensor VNetworkImpl::forward(const torch::Tensor& obs) { return head(encode(obs)); }

torch::Tensor VNetworkImpl::encode(const torch::Tensor& obs) { return encoder_(obs); }

torch::Tensor VNetworkImpl::head(const torch::Tensor& features) {
  return out_(hidden(h2_, n_h2_, hidden(h1_, n_h1_, features))).squeeze(1);
}

void polyak_update(torch::nn::Module& target, const torch::nn::Module& source, double tau) {
  torch::NoGradGuard no_grad;
  auto t = target.parameters();
  auto s = source.parameters();
  TORCH_CHECK(t.size() == s.size(), "polyak_update: modules differ");
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (tau >= 1.0)
      t[i].copy_(s[i]);
    else
      t[i].mul_(1.0 - tau).add_(s[i], tau);
  }
}

}  // namespace priorlab::nn
