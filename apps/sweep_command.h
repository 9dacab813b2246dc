// `safeqp sweep` as a function (the CLI glue around ExecuteSweep of
// io/sweep_engine.h): for `bench`, which times whole sweeps.
#ifndef SAFEQP_APPS_SWEEP_COMMAND_H_
#define SAFEQP_APPS_SWEEP_COMMAND_H_

#include <string>
#include <vector>

#include "safeqp/io/sweep_engine.h"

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

/// Runs (or resumes) a sweep as `safeqp sweep` does (messages, progress bar,
/// summary unless quiet, SIGINT stops it); returns the process exit code.
/// `result` (may be null) receives the engine's result.
int RunSweep(const SweepOptions& opt, SweepResult* result = nullptr);

}  // namespace safeqp::app

#endif  // SAFEQP_APPS_SWEEP_COMMAND_H_
