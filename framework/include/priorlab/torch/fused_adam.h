// Adam as torch::optim::Adam computes it, in one pass over each parameter instead of eight
// tensor operations (each a pass over memory, most with a temporary): the optimiser steps of an
// actor-critic update were a fifth of its time. Same state (AdamParamState: step, exp_avg,
// exp_avg_sq), so checkpoints of either load into the other; tensors it cannot take (not CPU
// float and contiguous, amsgrad, weight decay, sparse) go through torch::optim::Adam::step.
#pragma once

#include <torch/torch.h>

namespace priorlab::nn {

// The reference's optimiser: Keras' Adam with its defaults (beta2 0.999, epsilon 1e-7;
// docs/reference/paper.md, Optimisers), at learning rate lr and first-moment decay beta1 (0.9 for
// every network, 0.5 for the log multiplier / log temperature). LibTorch's own defaults differ
// (lr 1e-3, epsilon 1e-8).
inline constexpr double kKerasAdamBeta2 = 0.999, kKerasAdamEpsilon = 1e-7;
inline torch::optim::AdamOptions keras_adam(double lr, double beta1) {
  return torch::optim::AdamOptions(lr).betas({beta1, kKerasAdamBeta2}).eps(kKerasAdamEpsilon);
}

// A step that makes any parameter NaN or infinite (a non-finite gradient, an absurd learning
// rate) throws std::runtime_error naming `name`: the stage stops at that update, before a
// checkpoint could save the broken network (the check rides in the update loop: one integer OR
// per element, no extra pass over memory).
class FusedAdam : public torch::optim::Adam {
 public:
  using torch::optim::Adam::Adam;
  FusedAdam(const std::vector<torch::Tensor>& params, torch::optim::AdamOptions options, std::string name)
      : torch::optim::Adam(params, std::move(options)), name_(std::move(name)) {}
  torch::Tensor step(LossClosure closure = nullptr) override;

 private:
  std::string name_ = "a network";
};

}  // namespace priorlab::nn
