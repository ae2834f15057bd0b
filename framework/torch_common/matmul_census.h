// The encoder's matmuls counted, for `priorlab bench update`'s floor (docs/agents.md, "The floor").
//
// While the bench has counting on (priorlab_matmul_census_count, below), every matmul an
// image encoder runs is tallied by its shape and layout with the time spent in it. The floor is
// then each tallied shape timed alone, hot, on this thread count, by the best of: the primitive
// as the update runs it (its layouts and fused bias and ReLU), a plain row-major oneDNN matmul,
// and (fp32) OpenBLAS through at::mm; the sum of count x best time is the time an update's
// encoder arithmetic cannot go below on this machine.
//
// The host does not link torch, and each torch plugin has its own copy of this code, so the bench
// reaches each library's census through two C entry points torch plugins export beside their
// Boost.DLL descriptor:
//   void  priorlab_matmul_census_count(int on);      counting on (around each timed update) or off
//   char* priorlab_matmul_census_floor(int updates); the tally per update with its floor, as JSON
//                                                    (free() it); the tally is then cleared
#pragma once

#include <cstdint>

namespace priorlab::nn::census {

// One matmul as a layer runs it: C (m, n) = A (m, k) B (k, n), A or B read transposed from
// memory (stored as (k, m) or (n, k) row-major), bias and ReLU fused or not.
struct MatmulCall {
  std::int64_t m, k, n;
  bool a_transposed, b_transposed, bias_relu, bf16;
  const char* pass;  // "forward", "weight gradient", "input gradient"
};

// Whether a census is open (cheap: one relaxed atomic load).
bool counting();
// Adds one call of `call` that took `seconds`.
void record(const MatmulCall& call, double seconds);

}  // namespace priorlab::nn::census
