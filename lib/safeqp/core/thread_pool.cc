#include "safeqp/core/thread_pool.h"

#include <algorithm>

namespace safeqp {

namespace {
constexpr int kSpins = 20000;  // ~10-50 us of polling before sleeping
}  // namespace

ThreadPool::ThreadPool(int threads)
    : threads_(std::clamp(threads, 1, kMaxThreads)), cursors_(new Cursor[threads_]) {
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
  if (threads_ == 1 || n <= 1) {
    fn(0, n, 0);
    return;
  }
  Launch(n, 0, fn);
}

void ThreadPool::ParallelForDynamic(int n, int chunk,
                                    const std::function<void(int, int, int)>& fn) {
  chunk = std::max(chunk, 1);
  if (threads_ == 1 || n <= chunk) {
    for (int c = 0; c < n; c += chunk) fn(c, std::min(n, c + chunk), 0);
    return;
  }
  Launch(n, chunk, fn);
}

void ThreadPool::Launch(int n, int chunk, const std::function<void(int, int, int)>& fn) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    fn_ = &fn;
    n_ = n;
    chunk_ = chunk;
    for (int b = 0; b < threads_; ++b) {
      cursors_[b].next.store(static_cast<int>(static_cast<long>(n) * b / threads_),
                             std::memory_order_relaxed);
    }
    pending_.store(threads_ - 1);
    generation_.fetch_add(1);
  }
  wake_.notify_all();
  RunShare(0);
  for (int s = 0; s < kSpins && pending_.load(std::memory_order_acquire) > 0; ++s) {
  }
  if (pending_.load(std::memory_order_acquire) > 0) {
    std::unique_lock<std::mutex> lock(mu_);
    done_cv_.wait(lock, [this] { return pending_.load() == 0; });
  }
}

void ThreadPool::RunShare(int block) {
  const std::function<void(int, int, int)>& fn = *fn_;
  const int n = n_;
  if (chunk_ == 0) {
    const long T = threads_;
    fn(static_cast<int>(n * block / T), static_cast<int>(n * (block + 1) / T), block);
    return;
  }
  const long T = threads_;
  for (int o = 0; o < threads_; ++o) {  // own block first, then the others' leftovers
    const int b = (block + o) % threads_;
    const int end = static_cast<int>(n * (b + 1) / T);
    for (;;) {
      const int begin = cursors_[b].next.fetch_add(chunk_, std::memory_order_relaxed);
      if (begin >= end) break;
      fn(begin, std::min(end, begin + chunk_), block);
    }
  }
}

void ThreadPool::Worker(int block) {
  long seen = 0;
  for (;;) {
    for (int s = 0; s < kSpins && generation_.load(std::memory_order_acquire) == seen; ++s) {
    }
    {
      std::unique_lock<std::mutex> lock(mu_);
      wake_.wait(lock, [&] { return generation_.load() != seen; });
      seen = generation_.load();
      if (stop_) return;
    }
    RunShare(block);
    if (pending_.fetch_sub(1, std::memory_order_acq_rel) == 1) {
      std::lock_guard<std::mutex> lock(mu_);
      done_cv_.notify_one();
    }
  }
}

}  // namespace safeqp
