// Logged data as a numeric table: named columns, one row per sample (several
// interleaved records allowed). Two sources:
//
//   text   one header row of column names, then one row per sample; fields
//          separated by commas, semicolons, tabs or runs of whitespace
//          ("auto": comma if the header has one, else semicolon if it has one,
//          else whitespace). Blank lines and lines starting with '#' are skipped.
//          Headerless files: the column names are given (data.columns).
//          Only the requested columns are parsed: a non-numeric field there is an
//          error (file:line:column, column = 1-based field number and name);
//          empty fields and "nan" are NaN (the caller decides what NaN means).
//   hdf5   a trace written by `safeqp run` (io/trace_writer.h): run group
//          /<run> with t (T), p, v, v_star, v_c (T, agents, n), d, status
//          (T, agents). Each time step becomes one row per agent (agent-major
//          inside a step), with columns t, agent (0-based index among the
//          scenario's agents, also for a trace of output.agents), p_x, p_y, p_z,
//          v_x, ..., v_star_x, ..., v_c_x, ..., d, status (the axes and the
//          datasets present: output.fields may leave some out).
//
// Thread-safe (no shared state).
#ifndef SAFEQP_IDENT_LOG_TABLE_H_
#define SAFEQP_IDENT_LOG_TABLE_H_

#include <string>
#include <vector>

#include "safeqp/core/enum_names.h"
#include "safeqp/io/scenario_loader.h"

namespace safeqp::ident {

/// A numeric table; only the requested columns are held.
struct LogTable {
  std::string file;
  bool hdf5 = false;
  std::vector<std::string> all_columns;  ///< Every column the source has.
  std::vector<std::string> columns;      ///< The columns held, in request order.
  std::vector<int> source_column;        ///< 1-based field number of each held column.
  std::vector<double> values;            ///< rows x columns.size(), row-major.
  std::vector<int> line;                 ///< Source line per row (hdf5: time index k).
  int rows() const { return static_cast<int>(line.size()); }
  double at(int row, int col) const {
    return values[static_cast<size_t>(row) * columns.size() + col];
  }
  /// "file:line:column" of a field (hdf5: "file: /<run>/<dataset>[k]").
  LoadMessage Where(int row, int col, const std::string& message, bool warning = false) const;
};

/// Text format options.
enum class Delimiter { kAuto, kWhitespace, kComma, kSemicolon, kTab };
/// "auto", "whitespace", "comma", "semicolon", "tab" (as configs spell them).
const EnumNames<Delimiter>& DelimiterNames();
const char* ToString(Delimiter d);

/// Reads the requested columns of a text table. False with errors on failure
/// (missing columns are listed with the available ones). `columns` non-empty:
/// the file has no header row, these are its column names, and every row must
/// have exactly as many fields.
bool ReadTextTable(const std::string& path, Delimiter delimiter,
                   const std::vector<std::string>& wanted, LogTable* out,
                   std::vector<LoadMessage>* errors, const std::vector<std::string>& columns = {});

/// Reads a safeqp HDF5 trace; `run` "" picks the only run (error if several).
bool ReadTraceTable(const std::string& path, const std::string& run,
                    const std::vector<std::string>& wanted, LogTable* out,
                    std::vector<LoadMessage>* errors);

}  // namespace safeqp::ident

#endif  // SAFEQP_IDENT_LOG_TABLE_H_
