// A counting replacement of the global operator new/delete for tests that
// assert "no heap allocation". It is linked into the single test binary with
// every other test, so it counts only while a ScopedAllocationCount is alive;
// otherwise it forwards to malloc/free and costs one relaxed atomic load.
//
// Only operator new (every form: plain, array, nothrow, aligned) is counted.
// Memory taken with std::malloc directly (Eigen's dynamic matrices do this)
// is not seen; the filters' hot paths use fixed-size storage and the
// preallocated FilterWorkspace, so operator new is what a regression would hit
// (std::vector growth, std::string, std::function, ...).
#ifndef SAFEQP_TESTS_ALLOC_COUNTER_H_
#define SAFEQP_TESTS_ALLOC_COUNTER_H_

namespace safeqp_test {

/// Counts calls of the global operator new between construction and
/// destruction (or the last Reset). Not reentrant: one at a time. The count
/// covers allocations by every thread while the counter is alive.
class ScopedAllocationCount {
 public:
  ScopedAllocationCount();
  ~ScopedAllocationCount();
  ScopedAllocationCount(const ScopedAllocationCount&) = delete;
  ScopedAllocationCount& operator=(const ScopedAllocationCount&) = delete;

  /// Allocations counted so far.
  long count() const;
  /// Restarts the count from zero.
  void Reset();
};

}  // namespace safeqp_test

#endif  // SAFEQP_TESTS_ALLOC_COUNTER_H_
