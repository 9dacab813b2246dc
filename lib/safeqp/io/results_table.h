// Sweep results: one record per run, a crash-safe journal, and the HDF5
// results table.
//
// Journal (OUT.journal while a sweep runs): JSON lines. The first line is the
// header {"safeqp_sweep":1,"fingerprint":"<hex>","shard":"K/N","runs":R,"filters":[...],
// "parameters":[...]}; each further line is one finished run. A line is
// written and flushed as soon as its run finishes, so a killed sweep (even by
// SIGKILL) loses at most the runs in flight; a torn last line is dropped on
// resume.
//
// Results file (OUT.h5, written under a temporary name and renamed):
//   /results/run, point, filter (int32, R)       run index, point index, filter index
//   /results/seed (R)                             the point's seed
//   /results/param/<k> (R)                        parameter k (numeric; or strings: a vector
//                                                 value is its YAML flow text "[-2, 2]");
//                                                 attrs path, unit (FieldUnit, io/units.h)
//   /results/status, message                      strings (R)
//   /results/<metric> (R) or (R, L)               every metric of `run --json`; attrs unit
//                                                 (MetricUnit), boolean = 1 on 0/1 flags
//   /results attrs   parameter_paths, filter_names, fingerprint, shard, runs_total,
//                    complete (1 when every run of the shard is present)
//   /journal (uint8)                              the journal text (header + records):
//                                                 what `safeqp merge` reads back
// Rows are sorted by run index, so merged shards equal a single run's table.
#ifndef SAFEQP_IO_RESULTS_TABLE_H_
#define SAFEQP_IO_RESULTS_TABLE_H_

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "safeqp/core/simulator.h"

namespace safeqp {

/// Identity of the sweep a journal or results file belongs to.
struct SweepHeader {
  std::string fingerprint;  ///< 16 hex digits.
  int shard_k = 1, shard_n = 1;
  long runs_total = 0;  ///< Runs of the whole sweep (all shards).
  std::vector<std::string> filters;
  std::vector<std::string> parameters;
  std::string sweep_text, base_text;
};

/// One run's row.
struct RunRecord {
  long run = -1, point = -1;
  int filter = 0;
  std::uint64_t seed = 0;
  std::vector<std::string> params;  ///< Values as given to --set, ParameterPaths order.
  RunStatus status = RunStatus::kCompleted;
  std::string message;
  std::vector<std::pair<std::string, double>> numbers;
  std::vector<std::pair<std::string, std::string>> texts;
  std::vector<std::pair<std::string, std::vector<double>>> arrays;
};

/// Fills a record's metrics from a run summary (VisitMetrics; status/message
/// become the record's own fields).
void FillMetrics(const RunSummary& s, RunRecord* r);

std::string HeaderLine(const SweepHeader& h);
std::string RecordLine(const RunRecord& r);

/// Parses a journal text: header and records (a malformed line ends parsing;
/// `good_bytes` is the length of the well-formed prefix). False when there is
/// no valid header.
bool ParseJournal(const std::string& text, SweepHeader* header, std::vector<RunRecord>* records,
                  std::size_t* good_bytes, std::string* error);

/// Writes the results file; records must be sorted by run. False with *error.
bool WriteResults(const std::string& path, const SweepHeader& h,
                  const std::vector<RunRecord>& records, bool complete, std::string* error);

/// Reads the journal stored in a results file (`complete` from its attribute).
bool ReadResultsJournal(const std::string& path, std::string* journal, bool* complete,
                        std::string* error);

/// Writes the table as CSV (one row per run; array metrics as col[0], col[1], ...).
bool WriteCsv(const std::string& path, const SweepHeader& h, const std::vector<RunRecord>& records,
              std::string* error);

}  // namespace safeqp

#endif  // SAFEQP_IO_RESULTS_TABLE_H_
