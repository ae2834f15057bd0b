// The demonstrator interface: an expert (scripted driver or a person at the keyboard) that
// produces actions for an environment, reading the privileged scene if it wants.
#pragma once

#include "priorlab/environment.h"

namespace priorlab {

class Demonstrator {
 public:
  virtual ~Demonstrator() = default;
  virtual std::string style() const = 0;  // e.g. "aggressive"; recorded with every demo
  virtual void begin_episode(const Scene& scene) = 0;
  // Writes action_dim values in [-1, 1]. Returns false when the demonstrator gives up (a person
  // pressed Escape): the episode is discarded.
  virtual bool act(const void* obs, const Scene& scene, float* action) = 0;
};

}  // namespace priorlab
