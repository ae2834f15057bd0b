#include "mixture.h"

namespace priorlab::priors {

MixtureMoments mixture_moments(const torch::Tensor& means, const torch::Tensor& stds, double std_offset) {
  auto s = stds + std_offset;
  MixtureMoments out;
  out.mean = means.mean(0);
  // mean(s^2 + m^2) - mu^2 is the same sum as the paper's; clamped at 0 against rounding when
  // the members agree exactly (then it is mean(s^2) >= 0 up to float error).
  auto var = (s * s + means * means).mean(0) - out.mean * out.mean;
  out.std = var.clamp_min(0.0).sqrt();
  return out;
}

}  // namespace priorlab::priors
