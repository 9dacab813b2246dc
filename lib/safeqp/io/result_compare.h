// Comparison of two result files of one scenario (`safeqp compare`): two
// traces (io/trace_writer.h), two maps (apps/actions.cc) or two sweep tables
// (io/results_table.h), e.g. written by two safeqp versions or with two sets
// of options.
//
// Metrics compared, per kind (each metric is located by its group):
//   trace  per run group present in both: every attribute (the run's metrics of
//          `run --json`, the filter's parameters, the recording settings) and every
//          dataset (t, p, v, v_star, v_c, d, status, active, z, min_distance);
//          /obstacles
//   map    per filter group: every attribute (lipschitz, spacing, ...) and dataset
//          (x, y, v_star, speed, d, status, active, outside), the feasible_set
//          group's; /neighbors
//   sweep  per metric of the table: every run's value (runs matched by run index),
//          plus status and message
// A number pair (a, b) is within tolerance when |a - b| <= abs + rel max(|a|, |b|)
// (NaN equals NaN; infinities must be equal); arrays element by element (a
// shape that differs is a difference); texts must be equal.
//
// Bad input (the caller exits 2): a file that is not HDF5 or not a safeqp
// trace, map or sweep table; files of two kinds; of two scenarios (the
// scenario_name attribute; for sweeps, the base scenario's name and the swept
// parameters); a run group, filter group or metric present in one file only.
// Scenario texts that differ (same name) are reported as notes, not errors:
// comparing two option sets of one scenario is the point.
#ifndef SAFEQP_IO_RESULT_COMPARE_H_
#define SAFEQP_IO_RESULT_COMPARE_H_

#include <map>
#include <string>
#include <vector>

namespace safeqp {

struct Tolerance {
  double abs = 1e-9;  ///< Absolute, in the metric's unit.
  double rel = 1e-6;  ///< Relative to the larger magnitude.
};

struct CompareOptions {
  Tolerance tolerance;                      ///< Default for every metric.
  std::map<std::string, Tolerance> metric;  ///< By metric name (e.g. "min_distance", "p").
};

/// One metric at one place (a run group, a filter group, the sweep table).
struct MetricComparison {
  std::string where;   ///< E.g. "rprf" (run group), "/" or "results".
  std::string metric;  ///< E.g. "min_distance", "p".
  Tolerance tolerance;
  long elements = 0;    ///< Numbers (or texts) compared.
  long beyond = 0;      ///< Of those, outside the tolerance.
  double a = 0, b = 0;  ///< The pair with the largest excess over its tolerance.
  long worst = -1;      ///< Its index in the flattened array (for a sweep: the row).
  double max_abs = 0;   ///< Largest |a - b| over the elements.
  double max_rel = 0;   ///< Largest |a - b| / max(|a|, |b|).
  std::string note;     ///< For texts and shapes: what differs.
  bool differs() const { return beyond > 0; }
};

struct CompareReport {
  std::string kind;                ///< "trace", "map" or "sweep".
  std::string scenario;            ///< The scenario's name.
  std::vector<std::string> notes;  ///< E.g. the scenario texts differ (and where).
  std::vector<MetricComparison> metrics;
  bool differs() const;
};

/// Compares files `a` and `b`. False with *error (file and what is wrong) on
/// bad input; otherwise the report (which may list differences).
bool CompareResultFiles(const std::string& a, const std::string& b, const CompareOptions& options,
                        CompareReport* report, std::string* error);

/// Parses "METRIC=ABS,REL" (e.g. "min_distance=1e-6,0") into `options`;
/// false with *error.
bool ParseToleranceOption(const std::string& text, CompareOptions* options, std::string* error);

}  // namespace safeqp

#endif  // SAFEQP_IO_RESULT_COMPARE_H_
