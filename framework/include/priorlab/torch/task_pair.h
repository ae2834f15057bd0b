// Two pieces of work at once: one on the calling thread, one on a helper thread that lives as
// long as the process (so that its thread-local state, the oneDNN primitives above all, is made
// once). Each runs its torch ops on one thread: on two cores, independent network passes side by
// side use the cores better than every small op split in two, and each pass computes exactly
// what it computes alone.
#pragma once

#include <functional>

namespace priorlab::nn {

// Runs `here` on the calling thread and `there` on the helper thread, both with one torch
// thread, and returns when both are done (the calling thread's torch thread count restored).
// An exception from either is rethrown here (the first of here's, then there's). While the helper
// is busy with another caller's piece, both run here, one after the other.
void run_side_by_side(const std::function<void()>& here, const std::function<void()>& there);

}  // namespace priorlab::nn
