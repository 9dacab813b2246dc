// Fitting a modal model (ident/modal_model.h) of a given order to the
// estimation segments of a Dataset:
//
// 1. Subspace initialisation, PO-MOESP (Verhaegen & Verdult, "Filtering and
//    System Identification", ch. 9) on all estimation segments (multi-experiment
//    block-Hankel matrices), with block rows `horizon`: RQ factorisation of
//    [U_f; U_p; Y_p; Y_f], SVD of the Y_f-versus-past block gives the extended
//    observability matrix; A_d and C_d from its shift invariance. The sampling is
//    taken uniform at the median step here (initialisation only). For position
//    data the signal used is the step-mean velocity (p_k+1 - p_k) / h, an exact
//    LTI output of the sampled system with a direct term.
// 2. Continuous time: A_d's eigenvalues mu give poles log(mu) / h in real modal
//    coordinates (|mu| >= 1 or real mu <= 0, a sampling artefact, are reflected
//    to stable poles); C from C_d through the exact relation of the sampled
//    output; then B and every segment's initial state by linear least squares
//    with the exact per-step simulation, alternating with C (and p0) by least
//    squares, a few rounds.
// 3. Ceres Levenberg-Marquardt on the simulation (output) error of every
//    estimation segment, exact per-step ZOH, jointly over theta and each
//    segment's initial state; DENSE_QR, autodiff (DynamicAutoDiffCostFunction),
//    from several initial points (FitOptions::starts), the lowest cost kept.
//
// Thread-safe: the Dataset is only read.
#ifndef SAFEQP_IDENT_FIT_H_
#define SAFEQP_IDENT_FIT_H_

#include <Eigen/Core>
#include <string>
#include <vector>

#include "safeqp/core/enum_names.h"
#include "safeqp/ident/dataset.h"
#include "safeqp/ident/modal_model.h"

namespace safeqp::ident {

/// PO-MOESP result on the estimation data.
struct SubspaceData {
  int horizon = 0;
  double h = 0.0;  ///< Sampling step assumed, s (median).
  Eigen::VectorXd singular_values;
  Eigen::MatrixXd U;  ///< Left singular vectors (s p x s p).
  int columns = 0;    ///< Hankel columns used.
  bool ok = false;
  std::string why;  ///< When !ok.
};

/// Computes the RQ/SVD once (shared by every order of a range).
SubspaceData Moesp(const Dataset& data, int horizon);

/// Fit options (ModelConfig's numerical part).
struct FitOptions {
  int order = 4;
  bool unit_dc = false;
  bool offset = false;       ///< Per-segment velocity offset (ModalStructure::offset).
  bool feedthrough = false;  ///< Fit a direct feedthrough D (ModalStructure::feedthrough).
  /// Position data: minimise the error of the step-mean velocities
  /// (p_k+1 - p_k) / h_k instead of the positions (the position error prefiltered
  /// by (1 - q^-1) / h: drift no longer dominates; the model is still exact).
  bool increments = true;
  double sigma_min = 1e-3;
  int max_iterations = 200;
  /// Ceres threads. Above 1 the cost is summed in a thread-dependent order, so
  /// results change in the last bits (and LM may take another path): Identify
  /// uses 1 and runs fits in parallel instead.
  int threads = 1;
  double function_tolerance = 1e-8;
  /// Initial points (fit.cc): 1 = the subspace estimate only; 2 adds the
  /// subspace estimate of order - 1 with a fast real pole; more add the subspace
  /// poles perturbed in frequency. start_iterations 0: every start runs up to
  /// max_iterations and the lowest final cost wins (never worse than the first
  /// start alone); > 0: each runs that many, the best continues.
  int starts = 3;
  int start_iterations = 0;
};

/// How a fit ended (from Ceres' termination type).
enum class FitStatus {
  kConverged,       ///< Ceres CONVERGENCE.
  kIterationLimit,  ///< Ceres NO_CONVERGENCE (iteration or time limit).
  kFailed,          ///< Any other termination.
};
/// "converged", "iteration limit", "failed" (the reports' words).
const EnumNames<FitStatus>& FitStatusNames();
const char* ToString(FitStatus s);

/// Result of one order.
struct FitResult {
  ModalStructure structure;
  std::vector<double> theta;
  Eigen::MatrixXd A, B, C;                      ///< Continuous-time model (modal form, balanced).
  Eigen::MatrixXd D;                            ///< Feedthrough, p x m (zero without one).
  Eigen::MatrixXd A0, B0, C0;                   ///< The initial model (after step 2).
  std::string init_method;                      ///< "PO-MOESP" or the fallback's name.
  double initial_cost = 0.0, final_cost = 0.0;  ///< 1/2 sum of squared residuals.
  int iterations = 0;
  bool converged = false;  ///< Ceres reported CONVERGENCE.
  FitStatus status = FitStatus::kConverged;
  int starts = 1;                        ///< Initial points tried.
  std::vector<std::string> start_names;  ///< With several: each start ...
  std::vector<double> start_costs;       ///< ... and its cost after the short run.
  std::string termination;               ///< Ceres termination message.
  std::string ceres_brief;               ///< Summary::BriefReport().
  std::string ceres_full;                ///< Summary::FullReport().
  double seconds = 0.0;
  int residuals = 0;        ///< Scalar residuals.
  int free_parameters = 0;  ///< Parameters minus gauge, initial states included.
};

/// Fits a model of options.order states. False (with why) only when the data
/// cannot support the order.
bool FitModel(const Dataset& data, const SubspaceData& sub, const FitOptions& options,
              FitResult* out, std::string* why);

}  // namespace safeqp::ident

#endif  // SAFEQP_IDENT_FIT_H_
