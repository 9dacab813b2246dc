// Evaluation of any linear model (A, B, C) on a Dataset by simulation: exact
// per-step ZOH (the core's ActuationModel::Discretize, one discretisation per
// distinct step length), initial state of each segment by least squares (the
// output is linear in it: the usual "estimate initial condition" of
// simulation-error validation; every compared model gets the same treatment).
//
// Fit per output channel over a group of samples (a record within a set, or a
// whole set): fit % = 100 (1 - |y - yhat| / |y - mean(y)|), RMSE = |y - yhat| / sqrt(n).
// For position data the velocity is also compared: the mean velocity over each
// step, (p_k+1 - p_k) / h_k, measured against simulated (both computed the same
// way, so no differencing bias; the measured one carries differenced noise).
#ifndef SAFEQP_IDENT_EVALUATE_H_
#define SAFEQP_IDENT_EVALUATE_H_

#include <Eigen/Core>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "safeqp/core/actuation.h"
#include "safeqp/ident/dataset.h"

namespace safeqp::ident {

/// Sums for one output channel.
struct ChannelStats {
  double sse = 0.0, sum = 0.0, sumsq = 0.0;
  long n = 0;
  void Add(double y, double yhat);
  /// fit %, NaN when y is constant over the group.
  double Fit() const;
  double Rmse() const;
};

/// Fit of one group (per output channel).
struct GroupFit {
  std::vector<ChannelStats> output;    ///< On the measured signal (velocity or position).
  std::vector<ChannelStats> velocity;  ///< Position data: on step-mean velocities; else = output.
  int samples = 0;
  double MeanFit(bool velocity_signal) const;
};

/// A model's simulation of every segment and its fit tables.
struct Evaluation {
  std::string model_name;
  std::vector<Eigen::MatrixXd> y_hat;  ///< Per segment, T x p.
  std::vector<Eigen::VectorXd> x0;     ///< Per segment.
  GroupFit set[2];                     ///< [0] estimation, [1] validation.
  std::map<int, GroupFit> record[2];   ///< Per record index.
};

/// Exact simulation of (A, B, C) with optional position integrator. Not
/// thread-safe (caches discretisations).
class LinearSimulator {
 public:
  /// `offset`: a constant velocity offset b per segment (v = C z + b). `D`: a
  /// direct feedthrough (p x m; empty: none), v = C z + D u with u_k held on [t_k, t_k+1).
  LinearSimulator(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& C,
                  bool position, bool offset = false, const Eigen::MatrixXd& D = Eigen::MatrixXd());
  /// Outputs (T x p) from x0 = [p0 (position only); b (offset only); z0].
  Eigen::MatrixXd Simulate(const Segment& s, const Eigen::VectorXd& x0, bool with_input = true);
  /// Least-squares x0, then Simulate. `increments` (position data): x0
  /// minimises the error of the step-mean velocities instead of the positions.
  Eigen::MatrixXd SimulateFitted(const Segment& s, Eigen::VectorXd* x0, bool increments = false);
  int x0_size() const { return nz_ + (position_ ? p_ : 0) + (offset_ ? p_ : 0); }

 private:
  const ActuationStepper& StepperFor(double h);
  std::unique_ptr<ActuationModel> model_;
  std::map<long long, std::unique_ptr<ActuationStepper>> steppers_;
  Eigen::MatrixXd D_;
  int nz_, p_, m_, n_;
  bool position_, offset_;
};

/// Simulates every segment of `data` with x0 (and the offset b, when `offset`)
/// by least squares on the fit criterion (positions, or step-mean velocities
/// with `increments`), and tabulates.
Evaluation EvaluateModel(const std::string& name, const Eigen::MatrixXd& A,
                         const Eigen::MatrixXd& B, const Eigen::MatrixXd& C, const Dataset& data,
                         bool offset = false, bool increments = false,
                         const Eigen::MatrixXd& D = Eigen::MatrixXd());

}  // namespace safeqp::ident

#endif  // SAFEQP_IDENT_EVALUATE_H_
