// Verification of a linear actuation model against Assumption 1 of the paper
// (SPEC section 4): z' = A z + B v*, v = C z, with v* in R^m and v in R^m.
//
// With zeta = A z + B v* the tracking error vt = v - v* obeys
//   zeta' = A zeta + B v*',   vt = Cz zeta - (I + C A^-1 B) v*,   Cz = C A^-1.
// Reported, for A Hurwitz:
//   - stability margin max Re lambda(A) and every pole as natural frequency
//     wn = |lambda| (rad/s) and damping ratio -Re lambda / |lambda|;
//   - the unit-DC-gain residual r = |I + C A^-1 B| (spectral norm) against a tolerance;
//   - the Lyapunov IOS bound of the paper: W = zeta^T P zeta, Q = -(A^T P + P A) > 0,
//     0 <= xi < lambda_min(Q). Outside |zeta| <= 2 |B^T P| w / (lambda_min(Q) - xi),
//     w = sup |v*'|, W' <= -xi |zeta|^2, hence (Khalil, Thm 4.19)
//       |vt(t)| <= c exp(-rate t) |zeta(0)| + gain sup|v*'| + r |v*(t)|,
//       gain = 2 sqrt(lmax(P) lmax(Cz^T Cz) / lmin(P)) |B^T P| / (lmin(Q) - xi),
//       c    = sqrt(lmax(P) lmax(Cz^T Cz) / lmin(P)),   rate = xi / (2 lmax(P)).
//     The paper's choice is P = I, Q = -(A + A^T) (SPEC fixes the sign typo); it
//     needs A + A^T negative definite. A P solving A^T P + P A = -I (Q = I) exists
//     for every Hurwitz A and is reported as well; the headline bound is the
//     paper's when it applies, the Lyapunov-equation one otherwise. xi is chosen
//     as xi_fraction * lambda_min(Q) (default 1/2); the xi -> 0 limit of the gain
//     (no decay rate) is reported beside it.
//   - the peak-to-peak gain int_0^inf |Cz e^{At} B| dt (|.| spectral norm): the
//     L1 norm of the impulse response of v*' -> vt. For one input it is exactly
//     the induced L-infinity gain; for several inputs it bounds the Euclidean
//     induced gain from above. Computed by adaptive Gauss-Kronrod (7/15) quadrature
//     with a rigorous tail bound beyond the horizon; the reported error estimate
//     is twice the sum over panels of the change under one more bisection (a
//     heuristic: |K15 - G7| is unreliable at the kinks of |.|) plus the tail
//     bound; the requested
//     relative accuracy is 1e-8 (VerifyOptions::quadrature_rel_tol).
//   - the H-infinity norm sup_w sigma_max(Cz (iwI - A)^-1 B) of the same map, by a
//     frequency sweep refined by golden-section search, confirmed by the
//     Hamiltonian test (no imaginary-axis eigenvalue at (1 + 1e-6) times the norm).
// H-inf <= peak-to-peak <= the Lyapunov gain shows how conservative the bound is.
// All functions are pure and thread-safe.
#ifndef SAFEQP_IDENT_VERIFY_H_
#define SAFEQP_IDENT_VERIFY_H_

#include <Eigen/Core>
#include <string>
#include <vector>

namespace safeqp::ident {

/// One pole of A (complex pairs listed once, with im > 0).
struct Pole {
  double re = 0.0;                 ///< Real part, 1/s.
  double im = 0.0;                 ///< Imaginary part >= 0, rad/s.
  double natural_frequency = 0.0;  ///< |lambda|, rad/s.
  double damping = 0.0;            ///< -re / |lambda| (1 for a real stable pole).
};

/// The Lyapunov IOS bound for one choice of P.
struct LyapunovBound {
  std::string method;  ///< "paper (P = I, Q = -(A + A^T))" or "lyapunov (A^T P + P A = -I)".
  bool valid = false;  ///< False when Q is not positive definite (paper's P = I).
  std::string why_invalid;
  Eigen::MatrixXd P;
  double lambda_min_Q = 0.0, lambda_min_P = 0.0, lambda_max_P = 0.0;
  double norm_BtP = 0.0;        ///< |B^T P|.
  double norm_Cz = 0.0;         ///< sqrt(lmax(Cz^T Cz)) = |C A^-1|.
  double xi = 0.0;              ///< The xi used.
  double gain = 0.0;            ///< From sup|dv*/dt| (m/s^2) to |v - v*| (m/s), s.
  double gain_xi0 = 0.0;        ///< The xi -> 0 limit of `gain`.
  double transient_c = 0.0;     ///< c, dimension of |Cz| (s^0 for Cz zeta in m/s).
  double transient_rate = 0.0;  ///< rate, 1/s.
};

/// A quadrature result.
struct Integral {
  double value = 0.0;
  double error_estimate = 0.0;  ///< Absolute; quadrature estimate + tail bound.
  double horizon = 0.0;         ///< Integrated over [0, horizon], tail bounded beyond, s.
  int evaluations = 0;
  bool converged = false;
};

/// H-infinity norm result.
struct HinfNorm {
  double value = 0.0;
  double frequency = 0.0;  ///< rad/s at which the peak is attained.
  bool certified = false;  ///< Hamiltonian test passed at (1 + 1e-6) value.
};

/// Options of VerifyLinearModel.
struct VerifyOptions {
  double dc_gain_tolerance = 5e-3;   ///< Same default as ActuationSpec::dc_gain_tolerance.
  double xi_fraction = 0.5;          ///< xi = xi_fraction * lambda_min(Q); in [0, 1).
  double quadrature_rel_tol = 1e-8;  ///< Requested relative accuracy of the peak-to-peak gain.
};

/// Everything VerifyLinearModel reports.
struct VerifyReport {
  int states = 0, inputs = 0, outputs = 0;
  bool hurwitz = false;
  double stability_margin = 0.0;  ///< max Re lambda(A), 1/s (< 0 for Hurwitz A).
  std::vector<Pole> poles;        ///< Sorted by natural frequency.
  double dc_residual = 0.0;       ///< |I + C A^-1 B| (inf when A is singular).
  double dc_tolerance = 0.0;
  bool dc_ok = false;
  LyapunovBound paper;     ///< P = I.
  LyapunovBound lyapunov;  ///< A^T P + P A = -I.
  const LyapunovBound& headline() const { return paper.valid ? paper : lyapunov; }
  Integral peak_to_peak;  ///< int_0^inf |C A^-1 e^{At} B| dt, s (valid when hurwitz).
  HinfNorm hinf;          ///< ||C A^-1 (sI - A)^-1 B||_inf, s (valid when hurwitz).
  /// Assumption 1 holds: A Hurwitz and the DC residual within tolerance.
  bool passes() const { return hurwitz && dc_ok; }
};

/// Verifies (A, B, C). Preconditions (checked by ValidateLinear, except
/// stability, which is reported): A square nz x nz, B nz x m, C m x nz, finite.
VerifyReport VerifyLinearModel(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                               const Eigen::MatrixXd& C, const VerifyOptions& options = {});

/// Solves A^T P + P A = -Q for Hurwitz A (Bartels-Stewart on the complex Schur
/// form); P symmetric positive definite.
Eigen::MatrixXd SolveLyapunov(const Eigen::MatrixXd& A, const Eigen::MatrixXd& Q);

/// int_0^inf sigma_max(M e^{At} N) dt for Hurwitz A (adaptive G7K15, tail bound).
Integral ImpulseL1Norm(const Eigen::MatrixXd& A, const Eigen::MatrixXd& N, const Eigen::MatrixXd& M,
                       double rel_tol);

/// sup_w sigma_max(M (iwI - A)^-1 N) for Hurwitz A.
HinfNorm HinfNormOf(const Eigen::MatrixXd& A, const Eigen::MatrixXd& N, const Eigen::MatrixXd& M);

/// Poles of A (pairs once, im >= 0), sorted by natural frequency then real part.
std::vector<Pole> PolesOf(const Eigen::MatrixXd& A);

/// Human-readable multi-line report (each line indented by `indent`).
std::string VerifyText(const VerifyReport& r, const std::string& indent = "");
/// One JSON object.
std::string VerifyJson(const VerifyReport& r);

}  // namespace safeqp::ident

#endif  // SAFEQP_IDENT_VERIFY_H_
