// The image encoder's convolution stack on the CPU through oneDNN primitives called directly, as
// one autograd node (forward, and backward to the weights and biases).
//
// Why: the encoder is nearly all of an update's arithmetic (FACTS: 4.2 GFLOP at batch 32), and
// LibTorch 1.13 calls the same oneDNN kernels with a reorder of every weight and activation on
// the way in and out, a separate ReLU pass, and a conv kernel that is slow at the last layer's
// 2x2 output. Here the activations stay NHWC from the first layer to the last, ReLU is a fused
// post-op, and a layer with a tiny output (the last) runs as im2col + one matmul. Same arithmetic,
// other summation order: results agree with the torch path to float rounding
// (tests/plugins/torch_common: forward and every gradient).
#pragma once

#include <cstdint>
#include <vector>

#include <torch/torch.h>

namespace priorlab::nn {

enum class EncoderBackend { torch, onednn };

// The implementation image encoders use on the CPU: PRIORLAB_ENCODER_BACKEND=torch|onednn at
// start-up (default onednn), or set_encoder_backend. CUDA tensors always take the torch path.
EncoderBackend encoder_backend();
void set_encoder_backend(EncoderBackend backend);
const char* encoder_backend_name(EncoderBackend backend);

// conv (valid padding, square kernel, the given stride) -> ReLU, for each (weight, bias) pair of
// `params`, then global average pooling: (N, C, H, W) float CPU tensor in any memory format ->
// (N, C_out). Differentiable in the parameters, not in x (x must not require grad).
torch::Tensor onednn_conv_encoder(const torch::Tensor& x, const std::vector<torch::Tensor>& params,
                                  const std::vector<std::int64_t>& strides);

}  // namespace priorlab::nn
