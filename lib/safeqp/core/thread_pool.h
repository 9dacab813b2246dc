// A fixed pool of worker threads for the phases of one simulation step.
//
// ParallelFor(n, fn) splits [0, n) into `threads()` contiguous blocks, block b
// = [n b / T, n (b + 1) / T), runs fn(begin, end, b) for each (block 0 on the
// calling thread) and returns when all are done. The split depends only on n
// and T, and every caller in safeqp writes per-index results and reduces them
// afterwards in index order, so results do not depend on the thread count.
//
// ParallelForDynamic hands out fixed chunks of indices from a shared counter
// instead, for phases whose cost per index varies (the filter phase).
//
// Workers spin briefly, then sleep on a condition variable, so an idle pool
// costs no CPU and a step of ~1 ms pays only a few microseconds per phase.
//
// Thread safety: one thread drives the pool (ParallelFor is not reentrant).
#ifndef SAFEQP_CORE_THREAD_POOL_H_
#define SAFEQP_CORE_THREAD_POOL_H_

#include <atomic>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace safeqp {

/// Largest thread count accepted anywhere (run --threads, sweep --threads).
constexpr int kMaxThreads = 256;

class ThreadPool {
 public:
  /// `threads` >= 1 in total, counting the calling thread.
  explicit ThreadPool(int threads);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int threads() const { return threads_; }

  /// Runs fn(begin, end, block) over the blocks of [0, n) (see file comment).
  /// fn must not throw.
  void ParallelFor(int n, const std::function<void(int, int, int)>& fn);
  /// Runs fn(begin, end, thread) over the chunks [c, min(c + chunk, n)) of
  /// [0, n), c = 0, chunk, 2 chunk, ..., each taken by whichever thread is free
  /// (load balance for phases whose cost varies by index). Which thread runs a
  /// chunk varies between calls: callers use `thread` (0..threads()-1) only to
  /// pick per-thread scratch, so results do not depend on it. fn must not throw.
  void ParallelForDynamic(int n, int chunk, const std::function<void(int, int, int)>& fn);

 private:
  void Worker(int block);
  // Runs this thread's share of the current call (a block, or chunks).
  void RunShare(int block);
  void Launch(int n, int chunk, const std::function<void(int, int, int)>& fn);

  int threads_;
  std::vector<std::thread> workers_;
  std::mutex mu_;
  std::condition_variable wake_, done_cv_;
  const std::function<void(int, int, int)>* fn_ = nullptr;
  int n_ = 0;
  int chunk_ = 0;  // 0: static blocks (ParallelFor); > 0: ParallelForDynamic
  std::atomic<int> next_{0};
  std::atomic<long> generation_{0};
  std::atomic<int> pending_{0};
  bool stop_ = false;
};

}  // namespace safeqp

#endif  // SAFEQP_CORE_THREAD_POOL_H_
