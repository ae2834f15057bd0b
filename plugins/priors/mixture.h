// Moment matching of the deep ensemble (paper Sec. III-D, "Model uncertainty";
// docs/reference/paper.md, Expert prior): each member i gives (m_i, s_i); s_i is widened by a
// constant offset (0.1 in the reference code) and the Gaussian mixture of the M members is
// replaced by its first two moments:
//   mu      = 1/M sum m_i
//   sigma^2 = 1/M sum (s_i + offset)^2 + [1/M sum m_i^2 - mu^2]      (policy + model uncertainty)
// Units: the normalised action space [-1, 1].
#pragma once

#include <torch/torch.h>

namespace priorlab::priors {

struct MixtureMoments {
  torch::Tensor mean;  // (N, A)
  torch::Tensor std;   // (N, A)
};

// means, stds: (M, N, A) as the members output them (before the offset).
MixtureMoments mixture_moments(const torch::Tensor& means, const torch::Tensor& stds, double std_offset);

}  // namespace priorlab::priors
