#include "priorlab/torch/task_pair.h"

#include <condition_variable>
#include <exception>
#include <mutex>
#include <thread>

#include <ATen/Parallel.h>

namespace priorlab::nn {
namespace {

class Helper {
 public:
  Helper() : thread_([this] { loop(); }) {}
  ~Helper() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    thread_.join();
  }

  void start(const std::function<void()>* work) {
    std::lock_guard<std::mutex> lock(mutex_);
    work_ = work;
    error_ = nullptr;
    done_ = false;
    wake_.notify_all();
  }

  std::exception_ptr wait() {
    std::unique_lock<std::mutex> lock(mutex_);
    finished_.wait(lock, [this] { return done_; });
    return error_;
  }

 private:
  void loop() {
    at::set_num_threads(1);
    std::unique_lock<std::mutex> lock(mutex_);
    for (;;) {
      wake_.wait(lock, [this] { return stop_ || work_ != nullptr; });
      if (stop_) return;
      const std::function<void()>* work = work_;
      lock.unlock();
      std::exception_ptr error;
      try {
        (*work)();
      } catch (...) {
        error = std::current_exception();
      }
      lock.lock();
      work_ = nullptr;
      error_ = error;
      done_ = true;
      finished_.notify_all();
    }
  }

  std::mutex mutex_;
  std::condition_variable wake_, finished_;
  const std::function<void()>* work_ = nullptr;
  std::exception_ptr error_;
  bool done_ = true, stop_ = false;
  std::thread thread_;
};

Helper& helper() {
  static Helper h;
  return h;
}

}  // namespace

void run_side_by_side(const std::function<void()>& here, const std::function<void()>& there) {
  // One helper: a second caller while it is busy (another thread, or a call from inside `there`)
  // runs both pieces itself, one after the other, rather than wait for it.
  static std::mutex in_use;
  std::unique_lock<std::mutex> mine(in_use, std::try_to_lock);
  if (!mine.owns_lock()) {
    here();
    there();
    return;
  }
  Helper& h = helper();
  const int threads = at::get_num_threads();
  at::set_num_threads(1);
  h.start(&there);
  std::exception_ptr error;
  try {
    here();
  } catch (...) {
    error = std::current_exception();
  }
  std::exception_ptr other = h.wait();
  at::set_num_threads(threads);
  if (error) std::rethrow_exception(error);
  if (other) std::rethrow_exception(other);
}

}  // namespace priorlab::nn
