// Sweep results: one record per run, a crash-safe journal, and the HDF5
// results table.
//
// Journal (OUT.journal while a sweep runs): JSON lines. The first line is the
// header {"safeqp_sweep":1,"fingerprint":"<hex>","shard":"K/N","runs":R,"filters":[...],
// "parameters":[...],"sweep_text":...,"base_text":...,"base_sets":[...]}; each further line is one
// finished run. A line is written and flushed as soon as its run finishes, so a killed sweep (even
// by SIGKILL) loses at most the runs in flight; a torn last line is dropped on resume.
//
// Results file (OUT.h5, written under a temporary name and renamed):
//   /results/run, point (int32, R)               run index, point index
//   /results/filter (strings, R)                  the run's filter name
//   /results/seed (uint64, R)                     the point's seed
//   /results/param/<k> (R)                        parameter k, typed as the sweep's values:
//                                                 bool when all are YAML booleans, int64 when
//                                                 all are integers, float64 when all are
//                                                 numbers, else strings (a vector value is its
//                                                 YAML flow text "[-2, 2]"); attrs path, units
//                                                 (FieldUnit, io/units.h)
//   /results/status, message                      strings (R)
//   /results/<metric> (R) or (R, L)               every metric of `run --json`, typed as
//                                                 VisitMetrics reports it (float64, int64, or
//                                                 bool), float64 with NaN when some run lacks
//                                                 it; attrs units (MetricUnit), boolean = 1 on
//                                                 flags; (R, L) per-agent metrics also attrs
//                                                 agent_names (the base scenario's) and
//                                                 columns (L labels: agent names, or
//                                                 "name,k" for final_position)
//   /results attrs   parameter_paths, filter_names, fingerprint, shard, runs_total,
//                    complete (1 when every run of the shard is present),
//                    sweep, base_scenario (the two files' texts), base_sets (sweep --set)
//   /journal (scalar, variable-length UTF-8 string) the journal text (header + records):
//                                                 what `safeqp merge` reads back
// Every dataset carries a `units` attribute: SI, "1" when dimensionless, ""
// for text (a parameter's text values keep its field's unit: "[-2, 2]" in m).
// Texts are variable-length UTF-8 strings (h5_writer.h).
// Booleans are 8-bit HDF5 enums {FALSE, TRUE} (h5py reads numpy bool).
// tools/sweep_table.py loads the table into a pandas DataFrame.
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
  std::vector<std::string> base_sets;  ///< `sweep --set` overrides of the base scenario.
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
