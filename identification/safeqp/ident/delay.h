// Input delay (dead time) of an identified model: the fit shifts each input by
// an integer number of samples (DelayedInputs in ident/dataset.h); a model file
// carries the delay as extra states, the diagonal Pade approximant of
// e^{-s tau} of order N per delayed input, in series before the model:
//
//   w_a' = A_a w_a + B_a u_a,  u_a(t - tau_a) ~ C_a w_a + D_a u_a   (per input a)
//   [w; z]' = [A_w 0; B C_w A] [w; z] + [B_w; B D_w] u,  v = [0 C] [w; z]
//
// H_N(s) = sum_k c_k (-s tau)^k / sum_k c_k (s tau)^k, c_k = (2N - k)! N! /
// ((2N)! k! (N - k)!): all-pass (|H_N(i w)| = 1), H_N(0) = 1 (so C A^-1 B, and
// Assumption 1, are unchanged), poles in the open left half-plane, phase error
// below 1e-3 rad for w tau <= 1 at N = 3. The realisation is the controllable
// form in s tau, scaled back by 1 / tau (well conditioned for any tau > 0).
// Thread-safe (pure functions).
#ifndef SAFEQP_IDENT_DELAY_H_
#define SAFEQP_IDENT_DELAY_H_

#include <Eigen/Core>
#include <vector>

namespace safeqp::ident {

/// State-space (A, B, C, D) of the order-N diagonal Pade approximant of
/// e^{-s tau}: A N x N, B N x 1, C 1 x N, D = (-1)^N. tau > 0 s, N >= 1.
void PadeDelay(double tau, int order, Eigen::MatrixXd* A, Eigen::MatrixXd* B, Eigen::MatrixXd* C,
               double* D);

/// (A, B, C) with input a delayed by tau[a] s (0: no delay, no states) through
/// the order-N Pade approximant, as the series connection above. With a
/// feedthrough D (p x m, non-empty) the output is v = [D C_w, C] [w; z] + D D_w u,
/// returned in D_out.
void AppendInputDelays(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& C,
                       const std::vector<double>& tau, int order, Eigen::MatrixXd* A_out,
                       Eigen::MatrixXd* B_out, Eigen::MatrixXd* C_out,
                       const Eigen::MatrixXd& D = Eigen::MatrixXd(),
                       Eigen::MatrixXd* D_out = nullptr);

}  // namespace safeqp::ident

#endif  // SAFEQP_IDENT_DELAY_H_
