#include "judge.h"

namespace priorlab::env_sumo {

StepResult judge(const StepFacts& f) {
  StepResult result;
  if (f.collided) {
    result.outcome = Outcome::collision;
  } else if (!f.ego_present) {
    result.outcome = f.ego_arrived ? Outcome::success : Outcome::off_road;
  } else if (f.at_goal) {
    result.outcome = Outcome::success;
  } else if (f.at_dead_end) {
    result.outcome = Outcome::off_road;
  }
  if (result.outcome != Outcome::running) {
    result.terminated = true;
  } else if (f.steps >= f.max_steps) {
    result.truncated = true;
    result.outcome = Outcome::timeout;
  }
  if (result.outcome == Outcome::success) result.reward = 1.0;
  if (result.outcome == Outcome::collision || result.outcome == Outcome::off_road) result.reward = -1.0;
  if (f.shaped) result.reward += 0.001 * f.speed;
  return result;
}

}  // namespace priorlab::env_sumo
