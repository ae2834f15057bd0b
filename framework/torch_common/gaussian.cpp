#include "priorlab/torch/gaussian.h"

#include <cmath>

namespace priorlab::nn {

namespace {
const double kLogTwoPi = std::log(2.0 * M_PI);
}

torch::Tensor gaussian_log_prob(const torch::Tensor& x, const torch::Tensor& mean, const torch::Tensor& std) {
  auto z = (x - mean) / std;
  return (-0.5 * z * z - torch::log(std) - 0.5 * kLogTwoPi).sum(-1);
}

torch::Tensor gaussian_kl(const torch::Tensor& m1, const torch::Tensor& s1, const torch::Tensor& m2,
                          const torch::Tensor& s2) {
  auto var2 = s2 * s2;
  return (torch::log(s2 / s1) + (s1 * s1 + (m1 - m2) * (m1 - m2)) / (2.0 * var2) - 0.5).sum(-1);
}

torch::Tensor gaussian_entropy(const torch::Tensor& std) {
  return (torch::log(std) + 0.5 * (1.0 + kLogTwoPi)).sum(-1);
}

torch::Tensor tanh_log_prob(const torch::Tensor& u, const torch::Tensor& mean, const torch::Tensor& std,
                            double eps) {
  auto a = torch::tanh(u);
  return gaussian_log_prob(u, mean, std) - torch::log(1.0 - a * a + eps).sum(-1);
}

torch::Tensor gaussian_nll(const torch::Tensor& mean, const torch::Tensor& std, const torch::Tensor& y) {
  auto var = std * std + 1e-6;
  return 0.5 * (torch::log(var) + (y - mean) * (y - mean) / var).mean();
}

}  // namespace priorlab::nn
