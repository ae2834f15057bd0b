#include "priorlab/torch/fused_adam.h"

#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>

#include <ATen/Parallel.h>

#include "priorlab/torch/vector_clones.h"

namespace priorlab::nn {

namespace {

bool fusable(const torch::optim::OptimizerParamGroup& group) {
  const auto& options = static_cast<const torch::optim::AdamOptions&>(group.options());
  if (options.amsgrad() || options.weight_decay() != 0) return false;
  for (const auto& p : group.params()) {
    if (!p.grad().defined()) continue;
    const auto& g = p.grad();
    if (!p.device().is_cpu() || p.scalar_type() != torch::kFloat || !p.is_contiguous() || g.is_sparse() ||
        g.scalar_type() != torch::kFloat || !g.is_contiguous())
      return false;
  }
  return true;
}

// The element-wise sequence of torch::optim::Adam::step (LibTorch 1.13), scalars in float as the
// tensor kernels use them:
//   m = m * b1 + (1 - b1) * g;  v = v * b2 + (1 - b2) * g * g;
//   p = p - lr / (1 - b1^t) * m / (sqrt(v) / sqrt(1 - b2^t) + eps)
// Returns nonzero when a new parameter value is NaN or infinite (exponent bits all set).
PRIORLAB_VECTOR_CLONES
std::uint32_t adam_update(float* p, const float* g, float* m, float* v, std::int64_t n, float b1,
                          float one_minus_b1, float b2, float one_minus_b2, float inv_sqrt_bc2, float eps,
                          float neg_step) {
  std::uint32_t non_finite = 0;
  for (std::int64_t i = 0; i < n; ++i) {
    const float gi = g[i];
    const float mi = m[i] * b1 + one_minus_b1 * gi;
    const float vi = v[i] * b2 + one_minus_b2 * gi * gi;
    m[i] = mi;
    v[i] = vi;
    const float denom = std::sqrt(vi) * inv_sqrt_bc2 + eps;
    const float pi = p[i] + neg_step * (mi / denom);
    p[i] = pi;
    std::uint32_t bits;
    std::memcpy(&bits, &pi, sizeof bits);
    non_finite |= static_cast<std::uint32_t>((bits & 0x7f800000u) == 0x7f800000u);
  }
  return non_finite;
}

}  // namespace

torch::Tensor FusedAdam::step(LossClosure closure) {
  for (const auto& group : param_groups_)
    if (!fusable(group)) return torch::optim::Adam::step(std::move(closure));
  torch::NoGradGuard no_grad;
  torch::Tensor loss;
  if (closure != nullptr) {
    at::AutoGradMode enable_grad(true);
    loss = closure();
  }
  for (auto& group : param_groups_) {
    auto& options = static_cast<torch::optim::AdamOptions&>(group.options());
    const double beta1 = std::get<0>(options.betas()), beta2 = std::get<1>(options.betas());
    for (auto& p : group.params()) {
      if (!p.grad().defined()) continue;
      const auto key = c10::guts::to_string(p.unsafeGetTensorImpl());
      auto it = state_.find(key);
      if (it == state_.end()) {
        auto fresh = std::make_unique<torch::optim::AdamParamState>();
        fresh->step(0);
        fresh->exp_avg(torch::zeros_like(p, torch::MemoryFormat::Preserve));
        fresh->exp_avg_sq(torch::zeros_like(p, torch::MemoryFormat::Preserve));
        it = state_.emplace(key, std::move(fresh)).first;
      }
      auto& state = static_cast<torch::optim::AdamParamState&>(*it->second);
      state.step(state.step() + 1);
      const double bias_correction1 = 1 - std::pow(beta1, state.step());
      const double bias_correction2 = 1 - std::pow(beta2, state.step());
      auto& m = state.exp_avg();
      auto& v = state.exp_avg_sq();
      TORCH_CHECK(m.is_contiguous() && v.is_contiguous(), "FusedAdam: optimiser state is not contiguous");
      // Element-wise, so a parameter split between torch's threads gets the same bits.
      float* pp = p.data_ptr<float>();
      const float* gp = p.grad().data_ptr<float>();
      float* mp = m.data_ptr<float>();
      float* vp = v.data_ptr<float>();
      const float b1 = static_cast<float>(beta1), b2 = static_cast<float>(beta2);
      const float one_minus_b1 = static_cast<float>(1 - beta1), one_minus_b2 = static_cast<float>(1 - beta2);
      const float inv_sqrt_bc2 = static_cast<float>(1.0 / std::sqrt(bias_correction2));
      const float eps = static_cast<float>(options.eps()),
                  neg_step = static_cast<float>(-options.lr() / bias_correction1);
      std::atomic<std::uint32_t> non_finite{0};
      at::parallel_for(0, p.numel(), 32768, [&](std::int64_t begin, std::int64_t end) {
        non_finite.fetch_or(adam_update(pp + begin, gp + begin, mp + begin, vp + begin, end - begin, b1,
                                        one_minus_b1, b2, one_minus_b2, inv_sqrt_bc2, eps, neg_step));
      });
      if (non_finite.load() != 0)
        throw std::runtime_error(
            "Adam step of " + name_ + " (lr " + std::to_string(options.lr()) + ") made a parameter of " +
            std::to_string(p.numel()) +
            " values nan or inf: its gradient or the learning rate is not finite or too large");
    }
  }
  return loss;
}

}  // namespace priorlab::nn
