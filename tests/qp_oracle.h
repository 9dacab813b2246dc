// Brute-force reference for the projection QPs solved by core/qp_solver.h:
//
//   minimise 1/2 |x|^2 - q^T x   subject to   G x <= h,   x in R^n, n <= 4.
//
// The objective is strictly convex, so the optimum x* is unique when the
// feasible set is non-empty, and by Caratheodory's theorem it is the KKT point
// of some set S of at most n linearly independent rows:
//
//   (G_S G_S^T) lambda = G_S q - h_S,   x = q - G_S^T lambda,
//   lambda >= 0,   G x <= h.
//
// The oracle enumerates every such S (sizes 0..n, lexicographic), skips the
// linearly dependent ones, solves the small system with Eigen's dense
// column-pivoted QR (see ScoreSubset) and tests the two conditions. No
// accepted S means the feasible set is empty.
// It shares no code with the solver under test and is exponential in n; it is
// meant for n <= 4 and m up to a few dozen.
//
// Tolerances (all documented here so every test means the same thing):
//   dependence   S is dependent when the column-pivoted QR of its unit-normalised
//                rows has a pivot below kOracleDependenceTol (1e-9) times the
//                largest pivot: rows closer than ~1e-9 rad to a common subspace.
//   multiplier   lambda_k |g_k| >= -kOracleTol * (1 + max_j lambda_j |g_j|)
//                (the multipliers of the unit-normalised rows).
//   feasibility  g_k x - h_k <= kOracleTol * max(|g_k| max(1, |x|, |q|), |h_k|)
//                (invariant under scaling a row and its right-hand side).
// with kOracleTol = 1e-9. Every S is scored by its worst relative residual;
// the search stops at the first S scoring below kOracleStrictTol (1e-12), and
// otherwise keeps the best-scoring S, accepted when it scores below
// kOracleTol. Preferring the best score keeps a near-miss (a wrong S whose
// residuals happen to be ~1e-10) from winning over the true active set.
#ifndef SAFEQP_TESTS_QP_ORACLE_H_
#define SAFEQP_TESTS_QP_ORACLE_H_

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <vector>

namespace safeqp_test {

constexpr double kOracleDependenceTol = 1e-9;
constexpr double kOracleTol = 1e-9;
constexpr double kOracleStrictTol = 1e-12;

/// Result of the brute-force search.
struct OracleResult {
  bool feasible = false;
  std::array<double, 4> x{};   ///< The optimum (first n entries) when feasible.
  std::vector<int> active;     ///< The accepted S (rows in increasing order).
  std::vector<double> lambda;  ///< Its multipliers.
  double score = std::numeric_limits<double>::infinity();  ///< Worst relative residual.
  long subsets = 0;                                        ///< Subsets examined.
};

namespace oracle_detail {

using MatS = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 4, 4>;
using VecS = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 4, 1>;

// Worst relative violation of G x <= h, stopping early once above `stop`.
inline double PrimalResidual(int n, int m, const double* G, const double* h, const double* q,
                             const std::array<double, 4>& x, double worst, double stop) {
  double xn = 0.0, qn = 0.0;
  for (int i = 0; i < n; ++i) {
    xn += x[i] * x[i];
    qn += q[i] * q[i];
  }
  xn = std::max({1.0, std::sqrt(xn), std::sqrt(qn)});
  for (int j = 0; j < m; ++j) {
    double gx = 0.0, gn = 0.0;
    for (int i = 0; i < n; ++i) {
      gx += G[j * n + i] * x[i];
      gn += G[j * n + i] * G[j * n + i];
    }
    const double ref = std::max({std::sqrt(gn) * xn, std::fabs(h[j]), 1e-300});
    worst = std::max(worst, (gx - h[j]) / ref);
    if (worst > stop) return worst;
  }
  return worst;
}

// Worst relative residual of the KKT point of subset `s` (size k), or +inf when
// the rows are dependent. The equality-constrained projection is solved with
// the column-pivoted Householder QR of the unit-normalised rows,
// N_S^T P = Q R (N_S = D^{-1} G_S, D = diag |g_k|):
//   x = q - Q1 (Q1^T q - R^{-T} P^T D^{-1} h_S),  lambda = D^{-1} P R^{-1} (Q1^T q - ...),
// which is the normal-equation solution (G_S G_S^T) lambda = G_S q - h_S,
// x = q - G_S^T lambda, evaluated without forming G_S G_S^T: x stays accurate
// to ~1e-16 |q| even when the multipliers are large.
inline double ScoreSubset(int n, int m, const double* G, const double* h, const double* q,
                          const int* s, int k, std::array<double, 4>* x_out,
                          std::array<double, 4>* lambda_out) {
  std::array<double, 4> x{};
  for (int i = 0; i < n; ++i) x[i] = q[i];
  if (k == 0) {
    *x_out = x;
    return PrimalResidual(n, m, G, h, q, x, 0.0, kOracleTol);
  }
  MatS Nt(n, k);  // unit-normalised rows as columns
  VecS hn(k), norm(k);
  for (int r = 0; r < k; ++r) {
    double nr = 0.0;
    for (int i = 0; i < n; ++i) nr += G[s[r] * n + i] * G[s[r] * n + i];
    nr = std::sqrt(nr);
    if (nr == 0.0) return std::numeric_limits<double>::infinity();
    for (int i = 0; i < n; ++i) Nt(i, r) = G[s[r] * n + i] / nr;
    hn[r] = h[s[r]] / nr;
    norm[r] = nr;
  }
  Eigen::ColPivHouseholderQR<MatS> qr(Nt);
  qr.setThreshold(kOracleDependenceTol);
  if (qr.rank() < k) return std::numeric_limits<double>::infinity();
  const MatS R = qr.matrixR().topLeftCorner(k, k).template triangularView<Eigen::Upper>();
  const MatS Qfull = qr.householderQ();
  const MatS Q1 = Qfull.leftCols(k);
  const VecS Pth = qr.colsPermutation().transpose() * hn;
  const VecS c = R.transpose().template triangularView<Eigen::Lower>().solve(Pth);
  VecS qv(n);
  for (int i = 0; i < n; ++i) qv[i] = q[i];
  const VecS e = Q1.transpose() * qv - c;
  const VecS lam_perm = R.template triangularView<Eigen::Upper>().solve(e);
  const VecS lam_n = qr.colsPermutation() * lam_perm;
  const VecS xv = qv - Q1 * e;
  double lam_max = 0.0;
  for (int r = 0; r < k; ++r) lam_max = std::max(lam_max, std::fabs(lam_n[r]));
  double worst = 0.0;
  for (int r = 0; r < k; ++r) {
    worst = std::max(worst, -lam_n[r] / (1.0 + lam_max));
    (*lambda_out)[r] = lam_n[r] / norm[r];
  }
  for (int i = 0; i < n; ++i) x[i] = xv[i];
  *x_out = x;
  if (worst > kOracleTol) return worst;  // cheap reject before the primal test
  return PrimalResidual(n, m, G, h, q, x, worst, kOracleTol);
}

}  // namespace oracle_detail

/// Brute-force solution of the QP (see file comment). G is m x n row-major.
inline OracleResult OracleSolve(int n, int m, const double* G, const double* h, const double* q) {
  OracleResult best;
  std::array<int, 4> s{};
  std::array<double, 4> x{}, lambda{};
  const int kmax = std::min(n, m);
  for (int k = 0; k <= kmax; ++k) {
    for (int r = 0; r < k; ++r) s[r] = r;
    for (;;) {
      ++best.subsets;
      const double score = oracle_detail::ScoreSubset(n, m, G, h, q, s.data(), k, &x, &lambda);
      if (score < best.score) {
        best.score = score;
        best.x = x;
        best.active.assign(s.begin(), s.begin() + k);
        best.lambda.assign(lambda.begin(), lambda.begin() + k);
        if (score <= kOracleStrictTol) {
          best.feasible = true;
          return best;
        }
      }
      // Next k-combination of {0..m-1}.
      int r = k - 1;
      while (r >= 0 && s[r] == m - k + r) --r;
      if (r < 0) break;
      ++s[r];
      for (int t = r + 1; t < k; ++t) s[t] = s[t - 1] + 1;
    }
  }
  best.feasible = best.score <= kOracleTol;
  return best;
}

}  // namespace safeqp_test

#endif  // SAFEQP_TESTS_QP_ORACLE_H_
