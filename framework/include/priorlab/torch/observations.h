// Observations as the environment writes them -> the networks' input layout.
// Images: uint8 HWC stacks -> uint8 NCHW, which every image encoder reads as x / 255 (the same
// as a float NCHW input in [0, 1]). Vectors: float32 (N, d).
#pragma once

#include <cstdint>

#include <torch/torch.h>

#include "priorlab/environment.h"
#include "priorlab/torch/networks.h"

namespace priorlab::nn {

ObsLayout layout_of(const EnvSpec& spec);

// One converter per network input; `n` observations laid out back to back.
torch::Tensor observations_to_tensor(const ObsLayout& layout, const void* data, std::int64_t n);
// A batch already gathered as uint8 (N, H, W, C) or float (N, d) tensor.
torch::Tensor to_network_input(const ObsLayout& layout, const torch::Tensor& raw);

}  // namespace priorlab::nn
