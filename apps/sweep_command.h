// `safeqp sweep` as a function, for `reproduce` (see cmd_sweep.cc).
#ifndef SAFEQP_APPS_SWEEP_COMMAND_H_
#define SAFEQP_APPS_SWEEP_COMMAND_H_

#include <string>
#include <vector>

namespace safeqp::app {

struct SweepOptions {
  std::string sweep;
  std::string output;
  std::vector<std::string> sets;  ///< --set PATH=VALUE on the base scenario.
  int jobs = 0;                   ///< Parallel runs; 0: cores / threads.
  int threads = 1;                ///< Threads within each run (jobs x threads <= cores).
  std::string shard;              ///< "K/N" or "".
  std::string csv;
  std::string traces;  ///< Directory for per-run traces, "" for none.
  int decimate = 1;
  bool quiet = false;
};

/// Runs (or resumes) a sweep; returns the process exit code.
int RunSweep(const SweepOptions& opt);

}  // namespace safeqp::app

#endif  // SAFEQP_APPS_SWEEP_COMMAND_H_
