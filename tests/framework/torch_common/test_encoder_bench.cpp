// The image encoder and Adam, timed in one process (ctest -L bench): the torch path against the
// oneDNN one at batch 32 (forward, backward) and batch 1 (the prior's query per step), and
// LibTorch's Adam against FusedAdam over the four actor-critic networks' parameters. Prints one
// JSON line; docs/agents.md quotes it. Checks only that the oneDNN path is not the slower one.
#include <gtest/gtest.h>

#include <malloc.h>

#include <chrono>
#include <cstdio>

#include <nlohmann/json.hpp>

#include "priorlab/torch/fused_adam.h"
#include "priorlab/torch/networks.h"
#include "priorlab/torch/onednn_encoder.h"
#include "priorlab/torch/threads.h"

using namespace priorlab::nn;

namespace {

double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

template <class F>
double ms(F f, int reps = 30) {
  for (int i = 0; i < 5; ++i) f();
  const double t = now();
  for (int i = 0; i < reps; ++i) f();
  return 1e3 * (now() - t) / reps;
}

}  // namespace

TEST(Bench, OneDnnEncoderAndFusedAdam) {
  // As the host sets it (framework/src/cli/main.cpp): large blocks stay on the heap.
  mallopt(M_MMAP_THRESHOLD, 256 << 20);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  configure_threads(1);
  ObsLayout layout{{80, 80, 9}, true};
  Encoder encoder(layout);
  auto x32 = torch::rand({32, 9, 80, 80}).contiguous(at::MemoryFormat::ChannelsLast);
  auto x1 = torch::rand({1, 9, 80, 80}).contiguous(at::MemoryFormat::ChannelsLast);
  nlohmann::json out;
  for (auto backend : {EncoderBackend::torch, EncoderBackend::onednn}) {
    set_encoder_backend(backend);
    const std::string name = encoder_backend_name(backend);
    const double forward = ms([&] {
      torch::NoGradGuard no_grad;
      encoder->forward(x32);
    });
    const double both = ms([&] { encoder->forward(x32).sum().backward(); });
    out[name] = {{"forward32_ms", forward}, {"backward32_ms", both - forward}, {"forward1_ms", ms([&] {
                                                                                  torch::NoGradGuard no_grad;
                                                                                  encoder->forward(x1);
                                                                                })}};
  }
  set_encoder_backend(EncoderBackend::onednn);
  std::vector<torch::Tensor> params;
  for (int i = 0; i < 4; ++i)
    for (auto& p : GaussianPolicy(layout, 2, false)->parameters()) {
      p.mutable_grad() = torch::randn_like(p);
      params.push_back(p);
    }
  FusedAdam fused(params, torch::optim::AdamOptions(3e-4));
  torch::optim::Adam plain(params, torch::optim::AdamOptions(3e-4));
  out["adam_ms"] = {{"torch", ms([&] { plain.step(); })}, {"fused", ms([&] { fused.step(); })}};
  std::printf("[bench] %s\n", out.dump().c_str());
  EXPECT_LT(out["onednn"]["forward32_ms"].get<double>() + out["onednn"]["backward32_ms"].get<double>(),
            out["torch"]["forward32_ms"].get<double>() + out["torch"]["backward32_ms"].get<double>());
}
