// Identification data: the rows of a LogTable cut into segments.
//
// A *record* is the set of rows with one value of the record column (e.g. one
// agent of an interleaved log; the whole table when there is no record column).
// Within a record, rows are taken in file order and cut into *segments*: a new
// segment starts wherever a row is removed (by the row filter, by the split
// filters, or as a NaN row), where the estimation/validation set changes, and at
// a gap (a step longer than max_gap_factor x the median step). Each
// segment is a separate experiment with its own initial state. Time steps inside
// a segment may be uneven; the input is held constant over each step (ZOH) and
// every step is discretised exactly, nothing is resampled.
//
// Checks (each an error with file:line:column, or a documented warning):
//   time not strictly increasing within a record (error; hint when the log looks
//   interleaved without a record column); NaN in a used column (warning and the
//   row dropped, or an error with on_nan: error); gaps (warning with the count,
//   the segment is cut); segments shorter than
//   min_segment_samples (warning, dropped); no estimation rows (error); an input
//   constant over the estimation data (error: not exciting); an output constant
//   over the estimation data (warning: fit % undefined).
#ifndef SAFEQP_IDENT_DATASET_H_
#define SAFEQP_IDENT_DATASET_H_

#include <Eigen/Core>
#include <string>
#include <vector>

#include "safeqp/ident/ident_config.h"
#include "safeqp/ident/log_table.h"

namespace safeqp::ident {

/// One contiguous experiment.
struct Segment {
  int record = 0;                     ///< Index into Dataset::record_keys.
  bool validation = false;            ///< Validation set (else estimation).
  Eigen::VectorXd t;                  ///< Sample times, s, strictly increasing (T).
  Eigen::MatrixXd u;                  ///< Inputs, T x m (u.row(k) held on [t_k, t_k+1)).
  Eigen::MatrixXd y;                  ///< Measured outputs, T x p (velocity or position).
  int first_line = 0, last_line = 0;  ///< Source lines (hdf5: time indices).
  int samples() const { return static_cast<int>(t.size()); }
};

/// Segments plus what they mean.
struct Dataset {
  std::string file;
  int m = 0, p = 0;
  bool position = false;  ///< Outputs are positions p (p' = v = C z).
  std::vector<std::string> input_names, output_names;
  std::string record_column;        ///< "" when there is none.
  std::vector<double> record_keys;  ///< Record column value per record (0 without a column).
  /// Several data files: "file" or "file: column = key" per record (else empty).
  std::vector<std::string> record_names;
  std::vector<Segment> segments;
  double median_step = 0.0;  ///< s.
  int Samples(bool validation) const;
  int Segments(bool validation) const;
  /// "No = 1" or "all".
  std::string RecordName(int record) const;
};

/// Reads the table(s) named by `config` and builds the dataset; several files
/// are cut separately (each its own records) and pooled.
bool LoadDataset(const IdentConfig& config, Dataset* out, std::vector<LoadMessage>* errors,
                 std::vector<LoadMessage>* warnings);

/// Builds the dataset from a table already read (columns: see LoadDataset),
/// detrended per data.detrend; `final_checks` adds CheckDataset.
bool BuildDataset(const IdentConfig& config, const LogTable& table, Dataset* out,
                  std::vector<LoadMessage>* errors, std::vector<LoadMessage>* warnings,
                  bool final_checks = true);

/// The checks over the whole (pooled) data: some estimation data, a
/// validation set when split, every input exciting (errors), no constant
/// output (warning). `table` locates input columns.
void CheckDataset(const IdentConfig& config, const LogTable& table, Dataset* out,
                  std::vector<LoadMessage>* errors, std::vector<LoadMessage>* warnings);

/// The dataset with input a delayed by delay[a] samples: row k of every
/// segment's u becomes row max(k - delay[a], 0) (the first input held before
/// the segment starts).
Dataset DelayedInputs(const Dataset& data, const std::vector<int>& delay);

/// The columns LoadDataset needs from the table.
std::vector<std::string> NeededColumns(const IdentConfig& config);

}  // namespace safeqp::ident

#endif  // SAFEQP_IDENT_DATASET_H_
