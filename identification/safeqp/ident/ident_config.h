// Configuration of `safeqp identify` (identification/README.md documents the
// schema with examples). Plain value types; ReadIdentConfig fills them from
// YAML with located errors (unknown keys are errors), so nothing else knows
// YAML exists.
#ifndef SAFEQP_IDENT_IDENT_CONFIG_H_
#define SAFEQP_IDENT_IDENT_CONFIG_H_

#include <string>
#include <vector>

#include "safeqp/ident/log_table.h"
#include "safeqp/io/scenario_loader.h"

namespace safeqp::ident {

/// A row filter: a disjunction of conjunctions of `column OP number`
/// comparisons, e.g. "state == 55", "state == 55 or state == 56",
/// "No == 0 and tNow >= 40" ("and" binds tighter; && and || also accepted).
struct RowFilter {
  struct Cond {
    std::string column;
    enum class Op { kEq, kNe, kLt, kLe, kGt, kGe } op = Op::kEq;
    double value = 0.0;
  };
  std::vector<std::vector<Cond>> any_of;  ///< Empty: every row passes.
  std::string text;                       ///< As written.
  bool empty() const { return any_of.empty(); }
  /// Columns the filter reads.
  std::vector<std::string> Columns() const;
};

/// Parses `text`; on failure returns false with `why` (naming the character position).
bool ParseRowFilter(const std::string& text, RowFilter* out, std::string* why);

/// Where the data comes from and what its columns mean.
struct DataConfig {
  std::string file;  ///< The first of files.
  std::vector<std::string>
      files;  ///< Resolved relative to the config's directory; each its own records.
  /// Headerless text: the name of every column (empty: the first row is a header).
  std::vector<std::string> columns;
  /// Per segment, subtracted from every input and output: nothing, the mean, or
  /// the least-squares line in time (position outputs: of the positions).
  enum class Detrend { kNone, kMean, kLinear } detrend = Detrend::kNone;
  int detrend_line = 0, detrend_column = 0;  ///< Where data.detrend is.
  /// Units in the reports ("" = the quadrotor's: m/s for v* and velocities, m for positions).
  std::string input_unit, output_unit, time_unit = "s";
  enum class Format { kText, kHdf5 } format = Format::kText;
  Delimiter delimiter = Delimiter::kAuto;
  std::string run;                   ///< hdf5: run group ("" = the only one).
  std::string time;                  ///< Time column, s ("" when `rate` is given).
  double rate = 0.0;                 ///< Fixed sample rate, Hz (> 0 when `time` is "").
  std::vector<std::string> inputs;   ///< Input columns (v*), one per axis.
  std::vector<std::string> outputs;  ///< Output columns, one per axis.
  /// velocity: outputs are v; position: outputs are p with p' = v (the fit
  /// includes the integrator and an initial position per segment).
  enum class OutputKind { kVelocity, kPosition } output_kind = OutputKind::kVelocity;
  std::string record;  ///< Column splitting interleaved records ("" = one record).
  RowFilter filter;    ///< Rows kept (applied before the split).
  /// drop: rows with NaN in a used column are dropped with a warning and cut
  /// their segment; error: such a row is an error.
  enum class OnNan { kDrop, kError } on_nan = OnNan::kDrop;
  /// A step longer than max_gap_factor x the median step is a gap in the log:
  /// the segment is cut there (warning with the count). Shorter uneven steps are
  /// discretised exactly with the input held. A huge value holds over gaps too.
  double max_gap_factor = 5.0;
  /// Segments with fewer samples are dropped with a warning.
  int min_segment_samples = 20;
};

/// Estimation / validation split.
struct SplitConfig {
  enum class By { kNone, kFilter, kRecord, kTime } by = By::kNone;
  RowFilter estimation, validation;        ///< by: filter.
  std::vector<double> validation_records;  ///< by: record (values of the record column).
  double estimation_fraction = 0.7;        ///< by: time: first fraction of every record's duration.
};

/// Model structure and fit options.
struct ModelConfig {
  std::string name = "identified";
  std::string description;
  /// States nz (diagonal: per axis); a range selects by `select`.
  int order_min = 4, order_max = 4;
  /// bic: N ln(SSE/N) + k ln N on estimation data (N scalar residuals, k free
  /// parameters); aic: N ln(SSE/N) + 2k; validation: best validation fit.
  enum class Selection { kBic, kAic, kValidation } selection = Selection::kBic;
  /// coupled: one MIMO model (every input may drive every output); diagonal:
  /// one SISO model per axis (input a drives output a only; needs as many inputs
  /// as outputs), orders per axis, assembled block-diagonally (the paper's form).
  enum class Structure { kCoupled, kDiagonal } structure = Structure::kCoupled;
  bool unit_dc_gain = false;  ///< Constrain C A^-1 B = -I (Assumption 1).
  /// Fit a direct feedthrough D (v = C z + D u); excludes unit_dc_gain.
  bool feedthrough = false;
  /// Estimate a constant velocity offset per segment beside the initial state
  /// (a disturbance such as a drifting motion-capture frame); also applied to
  /// every compared model.
  bool offset = false;
  /// Position data: increment (default: the error of the step-mean velocities
  /// (p_k+1 - p_k) / h_k, simulated exactly through the model's integrator) or
  /// position (the position error; weights slow drift heavily and converges
  /// slowly). Ignored for velocity data.
  bool increments = true;
  int horizon = 0;  ///< Subspace block rows (0: max(ceil(2.5 nz_max / outputs) + 2, 15)).
  int max_iterations = 200;
  /// Initial points per order and the iterations of each before the best one
  /// continues (FitOptions::starts).
  int starts = 3;
  int start_iterations = 0;
  /// Fits (orders, axes) run in parallel on this many threads; the result does
  /// not depend on it.
  int threads = 2;
  double function_tolerance = 1e-8;
  /// Positive minimum damping rate sigma (1/s) of every mode: sigma = sigma_min + exp(theta).
  double min_damping_rate = 1e-3;
  /// Input delay in samples (of the median step): the input applied over step
  /// k is u_k-d (before a segment's first sample its first input is held).
  /// delay_min == delay_max: fixed; a range: every delay of it is fitted (with
  /// every order) and selected with the order. Coupled: one delay for every
  /// input; diagonal: one per axis. Written into the model file as an order
  /// delay_pade_order Pade approximant of the dead time d x median step per
  /// input (ident/delay.h).
  int delay_min = 0, delay_max = 0;
  int delay_pade_order = 3;
  int delay_line = 0, delay_column = 0;  ///< Where model.delay is (for data-dependent errors).
};

/// Names as configs spell them, in enumerator order: "none", "mean", "linear".
const EnumNames<DataConfig::Detrend>& DetrendNames();
/// "text", "hdf5" (a config may also say "auto": by the file's extension).
const EnumNames<DataConfig::Format>& DataFormatNames();
/// "velocity", "position".
const EnumNames<DataConfig::OutputKind>& OutputKindNames();
/// "drop", "error".
const EnumNames<DataConfig::OnNan>& OnNanNames();
/// "none", "filter", "record", "time".
const EnumNames<SplitConfig::By>& SplitByNames();
/// "bic", "aic", "validation".
const EnumNames<ModelConfig::Selection>& SelectionNames();
/// "coupled", "diagonal".
const EnumNames<ModelConfig::Structure>& StructureNames();
const char* ToString(DataConfig::Detrend x);
const char* ToString(DataConfig::Format x);
const char* ToString(DataConfig::OutputKind x);
const char* ToString(DataConfig::OnNan x);
const char* ToString(SplitConfig::By x);
const char* ToString(ModelConfig::Selection x);
const char* ToString(ModelConfig::Structure x);

/// Everything of one identification.
struct IdentConfig {
  std::string config_file;
  DataConfig data;
  SplitConfig split;
  ModelConfig model;
  /// Other model files evaluated on the same data (e.g. the paper's model).
  std::vector<std::string> compare;
  double dc_gain_tolerance = 5e-3;
};

/// Reads a config file. Paths inside are resolved relative to its directory.
bool ReadIdentConfig(const std::string& path, IdentConfig* out, std::vector<LoadMessage>* errors,
                     std::vector<LoadMessage>* warnings);

}  // namespace safeqp::ident

#endif  // SAFEQP_IDENT_IDENT_CONFIG_H_
