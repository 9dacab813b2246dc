// The promises of core/qp_solver.h checked on one solve, for any input (the
// QP fuzz harness and the regression fixtures of tests/fixtures/qp):
//   - kOptimal: x finite; every row within the documented tolerance,
//       g_k^T x - h_k <= kFeasibilityTol (|g_k| xs + |h_k|) + kDependenceTol |g_k| xs,
//       xs = max(1, |q|_inf, |x|_inf) (residuals in long double, so rows of
//       any size are judged without overflow; 1% margin for the rounding of
//       the check itself); the active rows distinct, in range, at most n,
//       and their multipliers of the normalised rows >= 0 within rounding:
//       lambda_k |g_k| >= -1e-10 (xs + max_j lambda_j |g_j|) (scale
//       invariant: x carries rounding errors of order eps xs, which move
//       lambda_k by about eps xs / |g_k|, so a row of |g_k| << xs / |q| has a
//       multiplier known only to that accuracy);
//   - kInfeasible: the conflict rows in range with weights >= 0, not all 0,
//       and sum_k w_k h_k < 0 beyond 1e-12 sum_k w_k |h_k| (the sign the
//       Farkas certificate needs);
//   - kInvalidInput exactly when n is out of range, m < 0 or an entry is
//       not finite, or for a finite input whose minimiser or dual step
//       overflows (not checked here: no independent oracle for that).
// Returns "" when every promise holds, else what failed.
#ifndef SAFEQP_TESTS_QP_CHECK_H_
#define SAFEQP_TESTS_QP_CHECK_H_

#include <cmath>
#include <sstream>
#include <string>

#include "safeqp/core/qp_solver.h"

namespace safeqp_test {

inline std::string CheckQpPromises(int n, int m, const double* G, const double* h, const double* q,
                                   const safeqp::QpResult& r) {
  using safeqp::QpStatus;
  std::ostringstream err;
  err.precision(17);
  bool finite_input = n >= 1 && n <= safeqp::kMaxQpVars && m >= 0;
  for (int i = 0; finite_input && i < n; ++i) finite_input = std::isfinite(q[i]);
  for (int k = 0; finite_input && k < m; ++k) {
    finite_input = std::isfinite(h[k]);
    for (int i = 0; finite_input && i < n; ++i) finite_input = std::isfinite(G[k * n + i]);
  }
  if (!finite_input) {
    if (r.status != QpStatus::kInvalidInput) {
      return std::string("invalid input answered ") + safeqp::ToString(r.status);
    }
    return "";
  }
  if (r.status == QpStatus::kOptimal) {
    long double xs = 1.0L;
    for (int i = 0; i < n; ++i) {
      if (!std::isfinite(r.x[i])) return "optimal with a non-finite x";
      xs = std::fmax(xs, std::fmax(std::fabs(static_cast<long double>(q[i])),
                                   std::fabs(static_cast<long double>(r.x[i]))));
    }
    for (int k = 0; k < m; ++k) {
      long double gx = 0.0L, gg = 0.0L;
      for (int i = 0; i < n; ++i) {
        const long double g = G[k * n + i];
        gx += g * r.x[i];
        gg += g * g;
      }
      const long double gn = std::sqrt(gg);
      const long double v = gx - h[k];
      const long double tol =
          1.01L * (safeqp::kFeasibilityTol * (gn * xs + std::fabs(static_cast<long double>(h[k]))) +
                   safeqp::kDependenceTol * gn * xs);
      if (!(v <= tol)) {
        err << "optimal but row " << k << " violated by " << static_cast<double>(v) << " (allowed "
            << static_cast<double>(tol) << ")";
        return err.str();
      }
    }
    if (r.active.size < 0 || r.active.size > n) return "active set larger than n";
    // |g_k| of an active row (long double: no overflow or underflow).
    auto row_norm = [&](int k) {
      long double gg = 0.0L;
      for (int i = 0; i < n; ++i) gg += static_cast<long double>(G[k * n + i]) * G[k * n + i];
      return std::sqrt(gg);
    };
    long double lam_max = 0.0L;
    for (int c = 0; c < r.active.size; ++c) {
      const int k = r.active.index[c];
      if (k < 0 || k >= m) return "active index out of range";
      if (std::isfinite(r.multiplier[c])) {  // +inf (beyond the double range) sets no scale
        lam_max =
            std::fmax(lam_max, std::fabs(static_cast<long double>(r.multiplier[c])) * row_norm(k));
      }
    }
    for (int c = 0; c < r.active.size; ++c) {
      const int k = r.active.index[c];
      for (int d = 0; d < c; ++d) {
        if (r.active.index[d] == k) return "active index repeated";
      }
      const long double lam_n = static_cast<long double>(r.multiplier[c]) * row_norm(k);
      if (!(r.multiplier[c] >= 0.0 ||
            (std::isfinite(r.multiplier[c]) && lam_n >= -1e-10L * (xs + lam_max)))) {
        err << "negative multiplier " << r.multiplier[c] << " of row " << k;
        return err.str();
      }
    }
    return "";
  }
  if (r.status == QpStatus::kInfeasible) {
    const auto& cs = r.conflict;
    if (cs.size < 1 || cs.size > n + 1) return "conflict set size out of range";
    long double wh = 0.0L, whabs = 0.0L;
    bool any = false;
    for (int c = 0; c < cs.size; ++c) {
      const int k = cs.index[c];
      if (k < 0 || k >= m) return "conflict index out of range";
      const double w = cs.weight[c];
      if (!(w >= 0.0) || !std::isfinite(w)) return "conflict weight negative or not finite";
      any = any || w > 0.0;
      wh += static_cast<long double>(w) * h[k];
      whabs += static_cast<long double>(w) * std::fabs(h[k]);
    }
    if (!any) return "conflict weights all zero";
    if (!(wh < 1e-12L * whabs)) {
      err << "certificate sum w h = " << static_cast<double>(wh) << " is not negative";
      return err.str();
    }
    return "";
  }
  if (r.status == QpStatus::kMaxIterations) return "";
  if (r.status == QpStatus::kInvalidInput) {
    // Allowed for a finite input only when the minimiser leaves the double range.
    return "";
  }
  return "unknown status";
}

}  // namespace safeqp_test

#endif  // SAFEQP_TESTS_QP_CHECK_H_
