// The benchmark cases of `safeqp bench` (see cmd_bench.cc for the
// measurement and bench_suite.cc for what each case does).
//
// Every case does a fixed amount of work per round, the same in every build
// of one suite version, so that two binaries can be compared round by round
// on the same inputs. A round reports the CPU time of its clock (the calling
// thread's CLOCK_THREAD_CPUTIME_ID for one-thread cases, the process's
// CLOCK_PROCESS_CPUTIME_ID for cases on several threads) and the wall time
// (steady clock) beside it. CPU time counts only the time the work ran on a
// core, so other processes on the machine do not add to it.
#ifndef SAFEQP_APPS_BENCH_SUITE_H_
#define SAFEQP_APPS_BENCH_SUITE_H_

#include <time.h>

#include <array>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace safeqp::app {

/// Version of the suite: the cases, their work per round and their units.
/// Results of different versions are not comparable.
constexpr int kBenchSuiteVersion = 2;

/// Named figures (beside a timing).
using Figures = std::vector<std::pair<std::string, double>>;

/// One timed round of a case.
struct BenchRound {
  double cpu = 0;   ///< Seconds on the case's clock.
  double wall = 0;  ///< Seconds of wall time.
  long ops = 0;     ///< Operations done (the unit's denominator).
  Figures extra;    ///< Further per-round figures (e.g. speed-ups), medians reported.
};

/// A case ready to run: its inputs are built.
struct PreparedCase {
  std::function<BenchRound()> round;
  Figures extra;  ///< Figures of the set-up itself (e.g. load time).
};

struct BenchCase {
  std::string name;
  std::string unit;            ///< E.g. "CPU ns/solve".
  double scale = 1e9;          ///< Seconds per operation x scale = figure in `unit`.
  bool process_clock = false;  ///< CLOCK_PROCESS_CPUTIME_ID (several threads).
  int threads = 1;
  int rounds = 20;  ///< Default number of timed rounds.
  /// Builds the inputs (untimed); nullopt with *error on bad input.
  std::function<std::optional<PreparedCase>(std::string* error)> setup;
};

/// The suite, in the order it runs; `scenarios` is the scenario folder.
std::vector<BenchCase> BenchSuite(const std::string& scenarios);

/// Seconds on `clock`.
double ClockSeconds(clockid_t clock);
/// The 1, 5 and 15 minute load averages (/proc/loadavg); NaN when unreadable.
std::array<double, 3> LoadAverages();
/// Peak resident set size of this process so far, MiB.
double PeakRssMiB();
/// /proc/cpuinfo's first model name, "unknown" when absent.
std::string CpuModel();

}  // namespace safeqp::app

#endif  // SAFEQP_APPS_BENCH_SUITE_H_
