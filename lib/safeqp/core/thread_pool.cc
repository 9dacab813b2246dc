#include "safeqp/core/thread_pool.h"

#include <algorithm>

namespace safeqp {

namespace {
constexpr int kSpins = 20000;  // ~10-50 us of polling before sleeping
}  // namespace

ThreadPool::ThreadPool(int threads) : threads_(std::clamp(threads, 1, kMaxThreads)) {
  workers_.reserve(threads_ - 1);
  for (int b = 1; b < threads_; ++b) workers_.emplace_back([this, b] { Worker(b); });
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
    generation_.fetch_add(1);
  }
  wake_.notify_all();
  for (std::thread& t : workers_) t.join();
}

void ThreadPool::ParallelFor(int n, const std::function<void(int, int, int)>& fn) {
  const long T = threads_;
  if (T == 1 || n <= 1) {
    fn(0, n, 0);
    return;
  }
  {
    std::lock_guard<std::mutex> lock(mu_);
    fn_ = &fn;
    n_ = n;
    pending_.store(threads_ - 1);
    generation_.fetch_add(1);
  }
  wake_.notify_all();
  fn(0, static_cast<int>(n / T), 0);
  for (int s = 0; s < kSpins && pending_.load(std::memory_order_acquire) > 0; ++s) {
  }
  if (pending_.load(std::memory_order_acquire) > 0) {
    std::unique_lock<std::mutex> lock(mu_);
    done_cv_.wait(lock, [this] { return pending_.load() == 0; });
  }
}

void ThreadPool::Worker(int block) {
  long seen = 0;
  for (;;) {
    for (int s = 0; s < kSpins && generation_.load(std::memory_order_acquire) == seen; ++s) {
    }
    const std::function<void(int, int, int)>* fn;
    int n;
    {
      std::unique_lock<std::mutex> lock(mu_);
      wake_.wait(lock, [&] { return generation_.load() != seen; });
      seen = generation_.load();
      if (stop_) return;
      fn = fn_;
      n = n_;
    }
    const long T = threads_;
    (*fn)(static_cast<int>(n * block / T), static_cast<int>(n * (block + 1) / T), block);
    if (pending_.fetch_sub(1, std::memory_order_acq_rel) == 1) {
      std::lock_guard<std::mutex> lock(mu_);
      done_cv_.notify_one();
    }
  }
}

}  // namespace safeqp
