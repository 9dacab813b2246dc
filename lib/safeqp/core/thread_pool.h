// A fixed pool of worker threads for the phases of one simulation step.
//
// ParallelFor(n, fn) splits [0, n) into `threads()` contiguous blocks, block b
// = [n b / T, n (b + 1) / T), runs fn(begin, end, b) for each (block 0 on the
// calling thread) and returns when all are done. The split depends only on n
// and T, and every caller in safeqp writes per-index results and reduces them
// afterwards in index order, so results do not depend on the thread count.
//
// ParallelForDynamic hands out fixed chunks of indices instead, for phases
// whose cost per index varies (the filter phase): each thread takes the
// chunks of its own block first, then those left in the others' (work
// stealing). An index thus mostly stays on the same thread from call to call,
// with its per-index data in that core's cache, and the load stays balanced.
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
#include <memory>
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
  /// Runs fn(begin, end, thread) over chunks of at most `chunk` indices of
  /// the blocks of [0, n), each taken by its block's thread or, once that
  /// thread is done, by another (load balance for phases whose cost varies by
  /// index; see the file comment). Which thread runs a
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
  // ParallelForDynamic: per block, the first index not yet taken (own cache line each).
  struct alignas(64) Cursor {
    std::atomic<int> next{0};
  };
  std::unique_ptr<Cursor[]> cursors_;
  std::atomic<long> generation_{0};
  std::atomic<int> pending_{0};
  bool stop_ = false;
};

}  // namespace safeqp

#endif  // SAFEQP_CORE_THREAD_POOL_H_
