// The sweep engine: the identity of a sweep, the execution of one run, and a
// whole sweep (or one shard of it) run in parallel into the results table of
// io/results_table.h, resumable from its journal; and the merge of shards.
//
// A sweep (core/sweep.h) is enumerated into runs r = point * filters + filter.
// Each finished run is appended to OUT.journal at once; running the same
// sweep into the same output again resumes from it, and a finished OUT of the
// same sweep is never recomputed. Runs are independent (each builds its own
// scenario from the sweep's base text, with its own seed), so the table is the
// same for any number of jobs and any completion order.
//
// Nothing here prints or exits: diagnostics go to SweepRunOptions::report (one
// line each, in the order they arise), and the outcome is a SweepOutcome;
// `safeqp sweep` (apps/cmd_sweep.cc) turns it into an exit code.
#ifndef SAFEQP_IO_SWEEP_ENGINE_H_
#define SAFEQP_IO_SWEEP_ENGINE_H_

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "safeqp/core/sweep.h"
#include "safeqp/io/results_table.h"

namespace safeqp {

/// The sweep's identity, the one definition of "the same sweep" for results
/// files and journals: SweepSpec::Fingerprint() (its text, its base
/// scenario's text and base_sets) and the text of every actuation model file
/// its points' scenarios read, in path order, so that a re-identified model
/// is never mixed into a finished or resumed sweep. File names are texts: an
/// axis whose values are all numbers or booleans (and the random parameters,
/// numbers) never names one, so the scenarios read are those of every
/// combination of the other axes' values, built from the base text (no file
/// but the model files is read). An unreadable model file counts as empty
/// (its runs fail).
std::uint64_t SweepIdentity(const SweepSpec& spec);

/// The filters a sweep runs: those it names, else every filter of its base
/// scenario (loaded with the first point's overrides).
std::vector<std::string> SweepFilters(const SweepSpec& spec);

/// The header of the results of `spec` run with `filters` in `shard`
/// (fingerprint: SweepIdentity in 16 hex digits).
SweepHeader MakeSweepHeader(const SweepSpec& spec, const std::vector<std::string>& filters,
                            const Shard& shard);

/// Where and how ExecuteRun writes a run's trace.
struct RunTraceOptions {
  std::string directory;  ///< DIR/run_<r>.h5 per run; "" for none.
  int decimate = 1;       ///< Record every K-th step (>= 1).
};

/// Runs run `run` of `spec` with `filters` (as SweepFilters): the point's
/// scenario built from spec.base_text with base_sets, the point's overrides
/// and its seed; `threads` threads within the run; `cancel` (may be null)
/// interrupts it (status kInterrupted). A scenario the loader refuses is a
/// record of status kBadInput with the loader's first message. With a trace
/// directory, the trace is kept in memory and written under a process-wide
/// lock (HDF5 is not thread-safe); when that file cannot be written,
/// *trace_error (may be null) receives why. Never throws.
RunRecord ExecuteRun(const SweepSpec& spec, const std::vector<std::string>& filters, long run,
                     int threads = 1, const RunTraceOptions& trace = RunTraceOptions(),
                     const std::atomic<bool>* cancel = nullptr, std::string* trace_error = nullptr);

/// How a sweep ends.
enum class SweepOutcome {
  kComplete,     ///< Every run of the shard completed; the table is written.
  kRunsFailed,   ///< The table is written; some runs did not complete (status, message), or
                 ///< a trace file could not be written, or a merge lacks shards.
  kInterrupted,  ///< Stopped early; the finished runs are in the journal.
  kBadInput,     ///< Refused before any run (options, output path, another sweep's files).
  kWriteFailed,  ///< The journal or the table could not be written (the journal keeps the runs).
};

/// How ExecuteSweep runs a sweep. Plain value type but for the callbacks.
struct SweepRunOptions {
  std::string output;  ///< The results table (OUT); the journal is OUT.journal.
  std::string csv;     ///< Also the table as CSV; "" for none.
  Shard shard;
  int jobs = 0;     ///< Parallel runs; 0: cores / threads; never more than that.
  int threads = 1;  ///< Threads within each run, 1..kMaxThreads.
  RunTraceOptions trace;
  /// Set by the caller (e.g. on SIGINT) to stop: runs in flight end as
  /// interrupted and are not journaled. The engine sets it itself when the
  /// journal cannot be written. May be null.
  std::atomic<bool>* stop = nullptr;
  /// Called with true just before the runs start and with false once every
  /// run in flight has ended (`safeqp sweep` catches SIGINT in between).
  std::function<void(bool)> running;
  /// Diagnostics, one line each without newline (errors and notes).
  std::function<void(const std::string&)> report;
  /// Called about every 200 ms while runs are computed: runs of the shard
  /// present, runs of the shard, runs completed by this call, seconds since
  /// the runs started.
  std::function<void(long present, long total, long completed_now, double seconds)> progress;
};

/// The result of ExecuteSweep or MergeSweepShards.
struct SweepResult {
  SweepOutcome outcome = SweepOutcome::kBadInput;
  SweepHeader header;
  std::vector<RunRecord> records;  ///< Every run present, sorted by run once the table is written.
  bool already_finished = false;   ///< OUT held the finished sweep: nothing was computed.
  long failed_runs = 0;            ///< Records whose status is not kCompleted.
};

/// Runs (or resumes) the sweep `spec` into opt.output: checks the options
/// and the output path, locks the output (io/output_guard.h), reuses a
/// finished table or the journal of the same sweep and shard (SweepIdentity;
/// another sweep's files are refused), runs the missing runs of the shard in
/// opt.jobs threads, and writes the table (and CSV) once every run is present,
/// removing the journal.
SweepResult ExecuteSweep(const SweepSpec& spec, const SweepRunOptions& opt);

/// Combines the finished shard files of one sweep into the table a single run
/// produces (rows sorted by run index; marked incomplete, outcome
/// kRunsFailed, when shards are missing); shards of different sweeps or
/// splits, and a shard given twice, are refused (kBadInput).
SweepResult MergeSweepShards(const std::vector<std::string>& inputs, const std::string& output,
                             const std::string& csv,
                             const std::function<void(const std::string&)>& report);

}  // namespace safeqp

#endif  // SAFEQP_IO_SWEEP_ENGINE_H_
