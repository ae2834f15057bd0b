#include "priorlab/torch/threads.h"

#include <dlfcn.h>

#include <mutex>

#include <torch/torch.h>

namespace priorlab::nn {

void configure_threads(int threads) {
  static std::once_flag once;
  std::call_once(once, [threads] {
    // OpenBLAS reads OPENBLAS_NUM_THREADS at load time; its setter covers a library loaded before
    // the runner could set the variable (tests, tools).
    using SetThreads = void (*)(int);
    if (auto set = reinterpret_cast<SetThreads>(::dlsym(RTLD_DEFAULT, "openblas_set_num_threads"))) set(1);
    at::set_num_threads(threads > 0 ? threads : 1);
    try {
      at::set_num_interop_threads(1);
    } catch (...) {
      // Already set by someone else in this process: harmless.
    }
  });
}

}  // namespace priorlab::nn
