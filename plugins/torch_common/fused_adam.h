// Adam as torch::optim::Adam computes it, in one pass over each parameter instead of eight
// tensor operations (each a pass over memory, most with a temporary): the optimiser steps of an
// actor-critic update were a fifth of its time. Same state (AdamParamState: step, exp_avg,
// exp_avg_sq), so checkpoints of either load into the other; tensors it cannot take (not CPU
// float and contiguous, amsgrad, weight decay, sparse) go through torch::optim::Adam::step.
#pragma once

#include <torch/torch.h>

namespace priorlab::nn {

class FusedAdam : public torch::optim::Adam {
 public:
  using torch::optim::Adam::Adam;
  torch::Tensor step(LossClosure closure = nullptr) override;
};

}  // namespace priorlab::nn
