// CPU threads for a torch plugin: torch's intra-op pool gets `threads`, the BLAS library one
// (docs/reference/paper.md, LibTorch: with OpenBLAS free to start its own threads beside torch's,
// an update took 3x as long). Call once per process, before the first tensor operation.
#pragma once

namespace priorlab::nn {

void configure_threads(int threads);

}  // namespace priorlab::nn
