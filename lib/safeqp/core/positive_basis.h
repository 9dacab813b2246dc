// Positive bases A^r for the reshaped feasible set (SPEC section 3,
// [eq.condition.Api], [eq.condition.J]).
//
// A^r in R^{n_p x n} (n = 2 or 3) must have
//   (1) unit rows;
//   (2) any n rows linearly independent;
//   (3) for every unit u: J(u) = {k : A^r_k u >= c_A} has at least n members,
//   (4) and u is a strictly positive combination of the rows in J(u)
//       (by Farkas' lemma this is the paper's condition [eq.condition.Api]);
// with 0 < c_A < 1.
#ifndef SAFEQP_CORE_POSITIVE_BASIS_H_
#define SAFEQP_CORE_POSITIVE_BASIS_H_

#include <Eigen/Core>
#include <string>
#include <vector>

namespace safeqp {

/// A^r with its constant c_A. Immutable value type.
struct PositiveBasis {
  Eigen::MatrixXd rows;  ///< n_p x n, unit rows.
  double c_A = 0.0;      ///< In (0, 1).
};

/// Outward normals of the regular n_p-gon, A^r_k = [cos(2 pi k/n_p), sin(2 pi k/n_p)],
/// k = 1..n_p, c_A = cos(2 pi/n_p). Requires odd n_p >= 5 (not checked here;
/// CheckPositiveBasis reports the failure).
PositiveBasis RegularPolygonBasis(int n_p);

/// n_p points of a (slightly jittered) Fibonacci lattice on the unit sphere
/// (3-D). c_A is set to 0.95 * LargestValidCA(rows), so the result passes
/// CheckPositiveBasis for every n_p in [13, 400] except 313 and 359, where a
/// triple of rows is nearly dependent (|det| < 1e-9).
PositiveBasis FibonacciSphereBasis(int n_p);

/// Numerical check of conditions (1)-(4) over a dense set of directions.
struct BasisCheck {
  bool ok = false;
  double max_row_norm_error = 0.0;    ///< max_k | |A_k| - 1 |.
  double min_subset_det = 0.0;        ///< min over n-subsets of |det|, in [0, 1].
  int min_card_J = 0;                 ///< min over sampled u of card J(u).
  int directions = 0;                 ///< Number of sampled directions.
  int directions_failed = 0;          ///< Directions failing (3) or (4).
  Eigen::VectorXd worst_direction;    ///< A failing direction (empty if none).
  std::vector<std::string> failures;  ///< One line per violated condition.
};

/// Checks conditions (1)-(4) for A (n_p x n, n = 2 or 3) and c_A. `samples`
/// directions: evenly spaced angles in 2-D (plus every row direction and every
/// bisector), a Fibonacci lattice in 3-D (plus every row direction).
/// Cost O(samples * n_p) plus O(n_p^n) for the independence test.
BasisCheck CheckPositiveBasis(const Eigen::MatrixXd& A, double c_A, int samples = 3600);

/// The largest c_A for which (3)-(4) hold over the same sampled directions:
/// for each u, the rows are taken by decreasing A_k u until u is strictly
/// inside their cone with at least n of them; the smallest such A_k u over
/// all u. Returns 0 when no c_A in (0, 1) works.
double LargestValidCA(const Eigen::MatrixXd& A, int samples = 3600);

/// True when u = sum_k lambda_k S_k with every lambda_k >= 1e-7 (S: rows).
bool StrictlyInCone(const Eigen::VectorXd& u, const Eigen::MatrixXd& S);

}  // namespace safeqp

#endif  // SAFEQP_CORE_POSITIVE_BASIS_H_
