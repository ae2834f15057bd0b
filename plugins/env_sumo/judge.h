// The judge of a step: what the environment's state after it means for the episode (its
// outcome, whether the MDP ended or was cut off) and the reward the paper gives for it. A pure
// function of the few facts SumoEnv reads from SUMO, so its rules are tested without SUMO.
//   outcome  collision first (the ego's box overlaps another, or SUMO saw it collide), then
//            leaving the network (at its route's end: the goal; elsewhere: off the road), then
//            the goal position, then the end of a lane that does not lead along its route (a
//            missed turn: off the road); otherwise the episode runs on, until the time cap
//            cuts it off (timeout, truncated: bootstrapped).
//   reward   +1 success, -1 collision or off road, 0 otherwise (the paper's sparse reward);
//            "shaped" adds 0.001 x speed (m/s) every step (its r' for SAC, PPO and GAIL).
// docs/reference/paper.md, Rewards (the reference gives an off-road end 0, see Disagreements).
#pragma once

#include "priorlab/environment.h"

namespace priorlab::env_sumo {

struct StepFacts {
  bool collided = false;     // the step ended in a collision of the ego
  bool ego_present = true;   // the ego is still in the network
  bool ego_arrived = false;  // it left the network at its route's end
  bool at_goal = false;      // on the goal edge at or past the goal position
  bool at_dead_end = false;  // at the end of a lane that does not lead along its route
  long steps = 0;            // steps taken so far in the episode, this one included
  long max_steps = 0;        // the time cap, in steps
  double speed = 0;          // the ego's speed, m/s (0 when it is gone)
  bool shaped = false;       // the shaped reward
};

StepResult judge(const StepFacts& facts);

}  // namespace priorlab::env_sumo
