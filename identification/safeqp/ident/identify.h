// The identification pipeline behind `safeqp identify`: load and cut the data
// (ident/dataset.h), PO-MOESP once, fit every order of the configured range
// (ident/fit.h), select one by the configured criterion, evaluate it and every
// comparison model on estimation and validation data (ident/evaluate.h), and
// verify the result (ident/verify.h). Reports as text, JSON and HDF5.
//
// Outcomes: bad input (config, data, compare models, too few samples for every
// order) are errors with locations; a fit that does not converge is a status in
// the report ("iteration limit" / "failed") and a warning beside the written
// model, not an abort. Not thread-safe per report.
#ifndef SAFEQP_IDENT_IDENTIFY_H_
#define SAFEQP_IDENT_IDENTIFY_H_

#include <string>
#include <vector>

#include "safeqp/ident/dataset.h"
#include "safeqp/ident/evaluate.h"
#include "safeqp/ident/fit.h"
#include "safeqp/ident/ident_config.h"
#include "safeqp/ident/verify.h"

namespace safeqp::ident {

/// One candidate order.
struct OrderResult {
  int order = 0;
  int axis = -1;  ///< Diagonal structure: the axis fitted; -1 for a coupled fit.
  int delay = 0;  ///< Input delay of this fit, samples (model.delay).
  bool ok = false;
  std::string why;  ///< When !ok.
  FitResult fit;
  Evaluation eval;
  double bic = 0.0, aic = 0.0;
  double est_fit = 0.0, val_fit = 0.0;  ///< Mean over outputs of the headline signal's fit %.
};

/// A model compared on the same data.
struct Comparison {
  std::string file, name;
  Eigen::MatrixXd A, B, C;
  Evaluation eval;
  VerifyReport verify;
};

/// Everything `safeqp identify` reports.
struct IdentifyReport {
  IdentConfig config;
  Dataset data;
  std::vector<LoadMessage> warnings;
  SubspaceData subspace;
  std::vector<OrderResult> orders;    ///< Every fit tried (per axis for diagonal).
  std::vector<int> chosen;            ///< Indices into orders: the selected fit (per axis).
  OrderResult model;                  ///< The identified model (assembled for diagonal).
  std::vector<int> delay;             ///< Selected input delay per input, samples.
  std::vector<double> delay_seconds;  ///< The same in s (samples x median step).
  /// The model as written and verified: model.fit's (A, B, C), with the input
  /// delays as Pade states in front (ident/delay.h) when any is nonzero.
  Eigen::MatrixXd A_out, B_out, C_out;
  Eigen::MatrixXd D_out;  ///< With model.feedthrough: D of the written model; else empty.
  bool verified = false;  ///< verify is filled (as many outputs as inputs, no feedthrough).
  VerifyReport verify;
  std::vector<Comparison> compared;
  double seconds_load = 0.0, seconds_total = 0.0;
  const OrderResult& best() const { return model; }
};

/// Outcome of Identify (the command decides the exit code).
enum class IdentifyOutcome {
  kIdentified,  ///< A model was identified (an unconverged selected fit or a selected order
                ///< at the top of the range is a warning in report->warnings).
  kBadInput,    ///< Bad input, including too few samples for every order; `errors` filled.
};

/// Runs the pipeline.
IdentifyOutcome Identify(const IdentConfig& config, IdentifyReport* report,
                         std::vector<LoadMessage>* errors);

/// Text report.
std::string IdentifyText(const IdentifyReport& r);
/// JSON report (one object).
std::string IdentifyJson(const IdentifyReport& r);
/// HDF5 report: measured and simulated signals per segment, model, fit tables;
/// every dataset has a `units` attribute (data.units, the quadrotor's m/s and
/// m by default; the model's states dimensionless: A in 1/s, B in 1/(s u)).
bool WriteIdentifyH5(const std::string& path, const IdentifyReport& r, std::string* error);
/// The identified model as a model file (with the fit summary as comment).
bool WriteIdentifiedModel(const std::string& path, const IdentifyReport& r, std::string* error);

}  // namespace safeqp::ident

#endif  // SAFEQP_IDENT_IDENTIFY_H_
