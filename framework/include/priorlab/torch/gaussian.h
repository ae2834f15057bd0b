// Diagonal-Gaussian algebra, written out because LibTorch 1.13 has no torch::distributions.
// All functions work on (N, A) tensors and reduce over the action dimension, giving (N).
#pragma once

#include <torch/torch.h>

namespace priorlab::nn {

// log N(x; mean, std) summed over dimensions.
torch::Tensor gaussian_log_prob(const torch::Tensor& x, const torch::Tensor& mean, const torch::Tensor& std);
// Analytic KL(N(m1, s1) || N(m2, s2)) summed over dimensions:
//   sum log(s2/s1) + (s1^2 + (m1 - m2)^2) / (2 s2^2) - 1/2
torch::Tensor gaussian_kl(const torch::Tensor& m1, const torch::Tensor& s1, const torch::Tensor& m2,
                          const torch::Tensor& s2);
// Differential entropy summed over dimensions: sum log s + A/2 (1 + log 2 pi).
torch::Tensor gaussian_entropy(const torch::Tensor& std);
// For a = tanh(u), u ~ N(mean, std): log pi(a) = log N(u) - sum log(1 - tanh(u)^2 + eps), eps 1e-6.
torch::Tensor tanh_log_prob(const torch::Tensor& u, const torch::Tensor& mean, const torch::Tensor& std,
                            double eps = 1e-6);
// The expert-prior fitting loss (docs/reference/paper.md, Expert prior):
// 0.5 mean(log(s^2 + 1e-6) + (y - m)^2 / (s^2 + 1e-6)).
torch::Tensor gaussian_nll(const torch::Tensor& mean, const torch::Tensor& std, const torch::Tensor& y);

}  // namespace priorlab::nn
