// A stand-in expert prior for tests: a fixed smooth function of the observation, so that cached
// and per-batch answers can be told apart from garbage. Counts its queries.
#pragma once

#include <cmath>
#include <cstdint>

#include "priorlab/prior.h"

namespace priorlab::testkit {

class StandInPrior : public Prior {
 public:
  StandInPrior(std::size_t obs_bytes, bool image, int action_dim)
      : obs_bytes_(obs_bytes), image_(image), action_dim_(action_dim) {}
  PriorFitReport fit(const std::string&, const std::string&) override { return {}; }
  void query(const void* obs, int n, float* mean, float* std) const override {
    for (int j = 0; j < n; ++j) {
      double s = 0;
      const auto* bytes = static_cast<const unsigned char*>(obs) + j * obs_bytes_;
      if (image_) {
        for (std::size_t i = 0; i < obs_bytes_; i += 97) s += bytes[i] / 255.0;
      } else {
        const float* f = reinterpret_cast<const float*>(bytes);
        for (std::size_t i = 0; i < obs_bytes_ / 4; ++i) s += f[i];
      }
      for (int a = 0; a < action_dim_; ++a) {
        mean[j * action_dim_ + a] = static_cast<float>(0.5 * std::tanh(s + a));
        std[j * action_dim_ + a] = static_cast<float>(0.3 + 0.1 * std::fabs(std::sin(s)));
      }
    }
    queries += n;
  }
  void save(const std::string&) const override {}
  void load(const std::string&) override {}
  mutable long queries = 0;

 private:
  std::size_t obs_bytes_;
  bool image_;
  int action_dim_;
};

}  // namespace priorlab::testkit
