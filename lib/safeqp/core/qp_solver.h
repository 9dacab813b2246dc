// Exact dual active-set solver for the tiny projection QPs of the safety filters.
//
//   minimise    1/2 |x|^2 - q^T x          x in R^n, 1 <= n <= kMaxQpVars
//   subject to  G x <= h                   G is m x n, row-major, m >= 0
//
// With an identity Hessian this is the Euclidean projection of q onto the
// polyhedron {x : G x <= h}. The method is Goldfarb & Idnani's dual active-set
// algorithm (Math. Programming 27, 1983) specialised to H = I: start at the
// unconstrained minimum x = q, repeatedly pick a violated constraint and move
// along the projection of its normal onto the null space of the active normals,
// dropping active constraints whose multiplier would turn negative. The active
// normals are always linearly independent, so at most n are active. The active
// set is kept as a thin QR factorisation (modified Gram-Schmidt with one
// re-orthogonalisation), rebuilt from scratch on a drop (n <= 4 makes that cheap).
//
// Infeasibility is detected exactly as in Goldfarb-Idnani: a violated
// constraint whose normal lies in the span of the active normals with no
// multiplier left to decrease. The conflicting constraints (a Farkas
// certificate: a non-negative combination of their rows that is zero while the
// same combination of right-hand sides is negative) are returned.
//
// Warm start: when the rows of a previous active set are independent and their
// equality-constrained minimiser (the projection of q onto their intersection)
// has multipliers >= 0, they are taken active at once: a state the method
// reaches by adding rows, from which it goes on to the same optimum; on a
// sequence of nearby problems it is usually the optimum, one scan of the rows
// away. Only an optimum is returned from such a start; otherwise, and when the
// set is not taken, the solve starts from q with the warm rows offered first
// when they are violated. Either way only the path changes, which
// Goldfarb-Idnani leaves free, never the optimum (up to the accuracy below).
//
// Tolerances (xs = max(1, |q|_inf, |x|_inf) at the current iterate x):
//   a row is violated when
//     g_k^T x - h_k > kFeasibilityTol * (|g_k| xs + |h_k|)   (1e-12),
//   a test invariant under scaling a row together with its h_k;
//   a normal is treated as dependent on the active normals when the norm of
//   its component orthogonal to them is below kDependenceTol * |g_k| (1e-11).
// Consequently a returned optimum satisfies
// g_k^T x <= h_k + 1e-12 (|g_k| xs + |h_k|) for every row, and
// near-parallel rows closer than 1e-11 in angle are treated as parallel: a
// violated row that depends on the active rows is reported infeasible only
// when the Farkas certificate's right-hand side sum w_k h_k is negative beyond
// rounding; otherwise it is judged with g_k replaced by its projection onto
// the active rows' span, where it holds, and is accepted. The certificate
// is also taken when its right-hand side is negative and the violation
// exceeds what the part z of g_p outside the span can cause (|z| xs plus the
// violation tolerance), whatever |x| is; so, were the active rows met
// exactly at x, an accepted row's residual would be at most |z| xs +
// kFeasibilityTol (|g_k| xs + |h_k|) <= kDependenceTol |g_k| xs +
// kFeasibilityTol (|g_k| xs + |h_k|), the bound every row of a returned
// optimum meets. The active rows hold at x only to rounding, and a dependent
// row sees that rounding times its coefficients in them, which nearly
// parallel active rows make large: an accepted row beyond the bound is
// brought within it by the least-norm move of x that changes each active
// row's residual by at most half its violation tolerance; when no such move
// does it, the solve answers kMaxIterations, never an optimum outside the bound.
// After each added row x is recomputed as the projection of q onto the
// active rows' intersection, so rounding errors do not accumulate over steps.
//
// Accuracy: the active rows fix x only to about eps xs / s, s the smallest
// singular value of the optimum's active rows, each normalised (1 for
// orthogonal rows, about the angle between two nearly parallel ones; rows
// closer than kDependenceTol count as parallel), and rounding at that level
// also decides which rows stay active. A returned optimum is within about
// eps xs / s of the minimiser of the rows as they hold within the
// tolerances above (1e-16 xs for well-separated rows; on the nearly parallel
// rows of tests/fixtures/qp/fuzz_row7_dependent_rounding.txt, s = 2.3e-11,
// it is 2.6e-7 off, within the 4.4e-5 this allows).
//
// Scale: every test above is invariant under scaling a row and its h_k by
// c > 0. Rows whose largest entry is outside [2^-100, 2^101) are scaled by a
// power of two into [1, 2) where they are used (entry by entry with
// std::ldexp, so subnormal rows too: the bits are those of the scaled row),
// and the violation test falls back from squares to a square root, and to
// units of xs, where the squares or the residual would overflow or
// underflow, so a row of any finite size counts. An objective with
// |q|_inf >= 2^512 is solved as (q, h) 2^-k, a power of two putting |q|_inf
// into [2^511, 2^512), and x and the multipliers are scaled back (a non-zero
// h_k that underflows keeps its sign). Multipliers beyond the double range
// are returned as +inf.
//
// Thread safety: Solve is a pure function of its arguments; no state, no
// allocation.
#ifndef SAFEQP_CORE_QP_SOLVER_H_
#define SAFEQP_CORE_QP_SOLVER_H_

#include <array>
#include <cstdint>

namespace safeqp {

/// Largest number of decision variables (3-D velocity + relaxation parameter).
constexpr int kMaxQpVars = 4;

/// Relative feasibility tolerance of the solver (see file comment).
constexpr double kFeasibilityTol = 1e-12;
/// Relative linear-dependence tolerance of the solver (see file comment).
constexpr double kDependenceTol = 1e-11;

/// Outcome of a solve. Statuses are results, never exceptions.
enum class QpStatus : std::int8_t {
  kOptimal = 0,        ///< x is the unique minimiser.
  kInfeasible = 1,     ///< {G x <= h} is empty; `conflict` names the rows.
  kMaxIterations = 2,  ///< Iteration limit hit (cycling on a degenerate instance), or
                       ///< no point within the tolerance found (see file comment).
  kInvalidInput = 3,   ///< n out of [1, kMaxQpVars], m < 0, a non-finite entry, or a
                       ///< finite input whose minimiser overflows the double range
                       ///< (or with a row no point of the double range meets,
                       ///< or whose multipliers the solve cannot keep in the
                       ///< double range: a dual step of size beyond it).
};

/// Human-readable name of a status ("optimal", "infeasible", ...).
const char* ToString(QpStatus status);

/// A set of at most kMaxQpVars row indices, in the order they were added.
struct ActiveSet {
  int size = 0;
  std::array<int, kMaxQpVars> index{};
  /// True when row k is in the set.
  bool Contains(int k) const {
    for (int i = 0; i < size; ++i) {
      if (index[i] == k) return true;
    }
    return false;
  }
};

/// Rows that together prove infeasibility: at most kMaxQpVars + 1 of them.
struct ConflictSet {
  int size = 0;
  std::array<int, kMaxQpVars + 1> index{};
  /// Non-negative weights w with sum_k w_k g_k = 0 and sum_k w_k h_k < 0 (up to
  /// one power-of-two factor for rows of very different sizes, so they stay finite).
  /// Checked on the rows as given before kInfeasible is returned: sum_k w_k h_k
  /// below 1e-12 sum_k w_k |h_k| in long double, else the answer is kMaxIterations.
  std::array<double, kMaxQpVars + 1> weight{};
};

/// Everything a solve returns.
struct QpResult {
  QpStatus status = QpStatus::kInvalidInput;
  /// Solution (first n entries). For kInfeasible / kMaxIterations: last iterate.
  std::array<double, kMaxQpVars> x{};
  /// Active rows at the solution, linearly independent.
  ActiveSet active;
  /// Lagrange multipliers of the active rows (same order), all >= 0 at optimum
  /// (+inf where the multiplier is beyond the double range).
  std::array<double, kMaxQpVars> multiplier{};
  /// Rows proving infeasibility (only for kInfeasible).
  ConflictSet conflict;
  /// Number of add and drop steps taken.
  int iterations = 0;
};

/// Solves the QP described in the file comment.
///
/// `G` is row-major m x n with row stride n; `h` has m entries; `q` has n.
/// `warm` (may be null) is a previous active set; indices outside [0, m) are
/// ignored and at most kMaxQpVars entries are read.
/// `max_iterations` <= 0 selects the default 4 (m + n) + 8.
/// Never allocates; never throws.
void SolveQp(int n, int m, const double* G, const double* h, const double* q, const ActiveSet* warm,
             QpResult* result, int max_iterations = 0);

}  // namespace safeqp

#endif  // SAFEQP_CORE_QP_SOLVER_H_
