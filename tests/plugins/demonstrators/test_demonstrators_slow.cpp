// The demonstrators' acceptance numbers on the 50 test flows of the reference (heavy) traffic
// (issue "Demonstrators recalibrated for heavy traffic"; docs/demonstrators.md): each driving
// style succeeds on at least 80 %, and conservative left turns are 3-6 s slower than aggressive
// ones (paper: 4-5 s). Real SUMO; about 15 s, hence the "slow" label.
#include <gtest/gtest.h>

#include "demo_eval.h"

namespace priorlab::demonstrators {
namespace {

TEST(DemonstratorsSlow, LeftTurnStylesOnTheTestFlows) { expect_left_turn_styles(Split::test, 50, 40); }

TEST(DemonstratorsSlow, RoundaboutOnTheTestFlows) {
  Stats s = evaluate("roundabout", "roundabout", Split::test, 50);
  EXPECT_GE(s.successes, 40) << "of " << s.episodes;
}

}  // namespace
}  // namespace priorlab::demonstrators
