// The expert-prior interface: pi_E derived from demonstrations (paper Sec. III-B/C), queried as a
// diagonal Gaussian (mean, std) per observation.
#pragma once

#include <string>

#include "priorlab/agent.h"

namespace priorlab {

struct PriorFitReport {
  Metrics final;            // e.g. train_nll, heldout_nll
  std::string metrics_csv;  // per-epoch rows written by fit, relative to the work dir
};

class Prior {
 public:
  virtual ~Prior() = default;
  // Fits pi_E from an HDF5 demonstration file; writes per-epoch metrics into work_dir.
  virtual PriorFitReport fit(const std::string& demonstrations, const std::string& work_dir) = 0;
  // n observations laid out as the environment writes them; mean and std get n * action_dim.
  virtual void query(const void* obs, int n, float* mean, float* std) const = 0;
  virtual void save(const std::string& dir) const = 0;
  virtual void load(const std::string& dir) = 0;
};

}  // namespace priorlab
