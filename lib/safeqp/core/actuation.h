// Actuation models: the uncertain system between the safety filter's output
// v* and the agent's actual velocity v [eq.def.v_i.actuation]. The filter never
// sees them. Each model is immutable and shareable across threads (Crocoddyl's
// model/data split): per-agent state z lives outside, and a model is turned
// into an ActuationStepper for one fixed step dt.
//
//   ideal         v = v*                                       (no state)
//   linear        z' = A z + B v*,  v = C z                    [eq.example.linearsystem]
//   first_order   v' = (v* - v) / tau per axis (linear with A = -1/tau, B = 1/tau, C = I)
//   saturated_lag v' = sat_amax((sat_vmax(v*) - v) / tau) per axis, v = z (nonlinear)
//
// Discretisation of one step of length dt with v* held (zero-order hold), the
// position integrator p' = v included:
//   linear models: exact, x_{k+1} = Phi x_k with x = [p; z; v*] and
//     Phi = expm(dt [0 C 0; 0 A B; 0 0 0]) (Van Loan's augmented exponential);
//   ideal: p += dt v*, exact;
//   saturated_lag: one classical RK4 step on (p, v).
#ifndef SAFEQP_CORE_ACTUATION_H_
#define SAFEQP_CORE_ACTUATION_H_

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "safeqp/core/enum_names.h"
#include "safeqp/core/problem.h"

namespace safeqp {

/// Advances (p, z) by one fixed step with v* held. Immutable; thread-safe.
class ActuationStepper {
 public:
  virtual ~ActuationStepper() = default;
  /// p: n entries, z: state_dim entries, both updated in place. No allocation.
  virtual void Step(double* p, double* z, const double* v_star) const = 0;
};

/// An actuation model. Immutable after construction; thread-safe.
class ActuationModel {
 public:
  virtual ~ActuationModel() = default;
  /// The ToString of its ActuationSpec::Type: "ideal", "linear", "first_order",
  /// "saturated_lag".
  virtual const char* kind() const = 0;
  /// Input/output dimension n (the position dimension).
  virtual int dim() const = 0;
  /// Dimension of z (0 for ideal).
  virtual int state_dim() const = 0;
  /// v = g(z, v*); writes n entries. No allocation.
  virtual void Output(const double* z, const double* v_star, double* v) const = 0;
  /// A state whose output is the velocity v0 at rest (z' = 0 for v* = v0);
  /// v0 = 0 gives z = 0; saturated_lag clamps v0 to vmax. Writes state_dim entries.
  virtual void SteadyState(const double* v0, double* z) const = 0;
  /// Discretisation for step dt > 0.
  virtual std::unique_ptr<ActuationStepper> Discretize(double dt) const = 0;
};

/// v = v*.
std::unique_ptr<ActuationModel> MakeIdealModel(int dim);

/// Linear model (A nz x nz, B nz x n, C n x nz, nz <= 64). `ValidateLinear` first.
/// `kind`: what kind() says (null: "linear"); a string that outlives the model.
std::unique_ptr<ActuationModel> MakeLinearModel(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                                                const Eigen::MatrixXd& C,
                                                const char* kind = nullptr);

/// First-order lag per axis with time constants tau (n entries, s, > 0).
std::unique_ptr<ActuationModel> MakeFirstOrderModel(const Eigen::VectorXd& tau);

/// Saturated first-order lag: tau, vmax (m/s), amax (m/s^2), each n entries > 0.
std::unique_ptr<ActuationModel> MakeSaturatedLagModel(const Eigen::VectorXd& tau,
                                                      const Eigen::VectorXd& vmax,
                                                      const Eigen::VectorXd& amax);

/// Shape and finiteness checks of (A, B, C) for position dimension `dim`, plus
/// stability: every eigenvalue of A must have negative real part. Paths "A",
/// "B", "C". The unit-DC-gain check of Assumption 1 is separate (DcGainResidual).
Problems ValidateLinear(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                        const Eigen::MatrixXd& C, int dim);

/// |I + C A^{-1} B| (spectral norm): 0 when the DC gain is exactly the identity.
double DcGainResidual(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& C);

/// Configuration of one agent's actuation model, with optional per-agent
/// uncertainty for Monte Carlo runs. Plain value type.
///
/// Uncertainty (each agent draws its own factors from its own seed; the
/// standard normal variates come from std::mt19937_64 through Box-Muller, so
/// they are the same on every platform):
///   time_scale_sigma  s = exp(sigma N(0,1)): the model runs s times slower.
///                     linear: A/s, B/s (poles scaled, DC gain C A^-1 B kept);
///                     first_order: tau s; saturated_lag: tau s, amax / s.
///   gain_sigma        g = 1 + sigma N(0,1) on the input: B g (linear and
///                     first_order models only; moves the DC gain away from -I,
///                     so Assumption 1 fails by |g - 1|).
struct ActuationSpec {
  enum class Type { kIdeal, kLinear, kFirstOrder, kSaturatedLag };
  Type type = Type::kIdeal;
  Eigen::MatrixXd A, B, C;          ///< linear.
  std::string model_file;           ///< Where A, B, C came from ("" when inline).
  Eigen::VectorXd tau, vmax, amax;  ///< first_order (tau), saturated_lag (all three).
  /// Largest accepted |I + C A^-1 B| (Assumption 1's unit DC gain) for linear models.
  double dc_gain_tolerance = 5e-3;
  /// Accept a linear model that fails the DC-gain check (a warning instead of an error).
  bool allow_unverified = false;
  double time_scale_sigma = 0.0;  ///< >= 0.
  double gain_sigma = 0.0;        ///< >= 0.

  /// Every problem for position dimension `dim`; paths relative to the spec.
  Problems Validate(int dim) const;
  /// The model of one agent; `seed` drives its uncertainty draws.
  std::unique_ptr<ActuationModel> Build(int dim, std::uint64_t seed) const;
  /// True when Build gives the same model for every seed (no uncertainty draws).
  bool Deterministic() const { return time_scale_sigma == 0.0 && gain_sigma == 0.0; }
  /// Same type and parameters (entries compared exactly; model_file, the
  /// tolerance and allow_unverified, which only steer validation, are ignored).
  bool SameModel(const ActuationSpec& o) const;
  /// state_dim() of the model Build makes, without building it: ideal 0,
  /// linear the rows of A, first_order and saturated_lag the entries of tau.
  int StateDim() const;
};

/// Actuation type names as scenario files spell them ("ideal", "linear", ...).
const EnumNames<ActuationSpec::Type>& ActuationTypeNames();
const char* ToString(ActuationSpec::Type t);

/// SplitMix64 step: a well-mixed 64-bit value from x (used to derive seeds).
std::uint64_t MixSeed(std::uint64_t x);

/// The identified Crazyflie model of SPEC section 4 (8 states, 2-D).
void CrazyflieModel(Eigen::MatrixXd* A, Eigen::MatrixXd* B, Eigen::MatrixXd* C);

}  // namespace safeqp

#endif  // SAFEQP_CORE_ACTUATION_H_
