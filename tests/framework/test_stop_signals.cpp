// Stop signals (SIGINT, SIGTERM) are counted by a thread of their own, never on the thread that
// works (stages/stage.cpp, install_stop_handlers): delivered there, a handler ran on the training
// thread's stack and interrupted its system calls, and stages stopped soon after resuming died of
// a corrupted heap (docs/testing.md, "Stop signals"). Its own binary: the count stays raised.
#include <gtest/gtest.h>

#include <chrono>
#include <csignal>
#include <thread>

#include <pthread.h>
#include <time.h>
#include <unistd.h>

#include "stages/stage.h"

using namespace priorlab;

TEST(StopSignals, AreCountedByTheirOwnThreadAndNeverInterruptTheWorkingOne) {
  install_stop_handlers(/*on_own_thread=*/true);
  sigset_t mask;
  ASSERT_EQ(::pthread_sigmask(SIG_BLOCK, nullptr, &mask), 0);
  EXPECT_TRUE(sigismember(&mask, SIGINT));
  EXPECT_TRUE(sigismember(&mask, SIGTERM));
  const int before = stop_level();
  // A signal sent while this thread sleeps in a system call: the sleep runs its whole time (a
  // handler on this thread would end it early with EINTR), and the stop is counted all the same.
  std::thread sender([] {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    ::kill(::getpid(), SIGINT);
  });
  timespec want{0, 300 * 1000 * 1000}, left{0, 0};
  const int slept = ::nanosleep(&want, &left);
  sender.join();
  EXPECT_EQ(slept, 0) << "the sleep was interrupted, " << left.tv_nsec / 1000000 << " ms left";
  for (int i = 0; i < 100 && stop_level() == before; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_EQ(stop_level(), before + 1);
  // SIGTERM counts the same; the count stops at 2 (stop at once).
  ::kill(::getpid(), SIGTERM);
  ::kill(::getpid(), SIGTERM);
  for (int i = 0; i < 100 && stop_level() < 2; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_EQ(stop_level(), 2);
}
