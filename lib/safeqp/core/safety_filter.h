// The three QP safety filters of SPEC section 3 behind one interface.
//
// For agent i at p_i with neighbours j (other agents and obstacles alike),
// pt_ij = p_i - p_j, phat_ij = pt_ij / |pt_ij|, a^o_j = alpha_V(V(pt_ij) - mu(0)):
//
//   Conventional [eq.def.QP.conventional]   decision v* in R^n
//     min 1/2 |v*|^2 - v^cT v*   s.t.  -phat_ij^T v* + a^o_j <= 0 for all j.
//     QP rows: j = 0..m-1 (neighbour j).
//   RP [eq.def.QP.non_Lipschitz]            decision u = [v*; d_i] in R^{n+1}
//     min 1/2 |u|^2 - [v^c; delta]^T u  s.t.  -phat_ij^T v* + a^s_j d_i <= 0,
//     0 <= d_i <= delta, a^s = a^o / delta [eq.QP2.domian.ai].
//     QP rows: j = 0..m-1 (neighbour j), m (d_i >= 0), m+1 (d_i <= delta).
//   RPRF [eq.def.calP'_i]                   decision u = [v*; d_i] in R^{n+1}
//     same objective and bounds, rows A^r_k v* + a^r_k d_i <= 0 with
//     K = A^r (A^s)^T, phi_kj = K_kj a^s_j - sat(c_K (c_A - K_kj)) (K_kj a^s_j + c_P/delta),
//     a^r_k = max_j phi_kj [eq.chi.A_ia_i, eq.reshapedfeasibleset.api].
//     QP rows: k = 0..n_p-1 (row k of A^r), n_p (d_i >= 0), n_p+1 (d_i <= delta).
//     Braking [eq.def.v*_i.controller]: once d_i = 0, v* = 0 for ever after
//     (latched in FilterState).
//
// Exact braking decision (RPRF). The rows are homogeneous in (v*, d_i), so the
// set of feasible d_i is either {0} or all of [0, delta]: it is [0, delta]
// exactly when P_w = {w : A^r w <= -a^r} is non-empty. A solver tolerance
// eps lets d_i through (even d_i ~ delta) when P_w is empty by a hair
// (mu = min_w max_k (A^r_k w + a^r_k) ~ eps / delta). After the QP:
//   - d_i <= kBrakingTol * delta: braking;
//   - else w = v*/d_i is checked against P_w in its own units: when
//     max_k (A^r_k w + a^r_k) <= kPwWitnessTol * max_k |a^r_k|, w witnesses
//     P_w != {} and the QP's solution stands;
//   - otherwise (rare: only where P_w is empty or nearly so) P_w is decided by
//     projecting w onto it with SolveQp in units of max_k |a^r_k| (rows A^r,
//     right-hand side -a^r / max|a^r|, relative tolerance ~1e-12): braking
//     when that QP is infeasible.
// So positions where P_w is empty by more than ~1e-12 max|a^r| brake, with
// v* = 0 and d_i = 0 exactly.
//
// Braking release (beyond the paper; FilterParams::braking, RPRF only). The
// default, release = latch, is the paper's rule above. With release =
// when_feasible the latch is replaced by a per-agent hold in FilterState:
//   - a braking answer (P_w = {} now) sets the hold: v* = 0, d_i = 0;
//   - while held, the agent stays braking until P_w has a margin, i.e. some
//     v with A^r v + a^r delta <= -margin on every row (margin in m/s: the
//     slack of every reshaped row at d_i = delta), decided by projecting onto
//     {A^r w <= -(a^r + margin / delta)} as the braking decision does; then
//     the hold is released;
//   - from a release, the answer (v_QP, d_QP) of the QP is scaled by
//     s_k = min(1, k dt_control / ramp) at the k-th update after it (k = 1 at
//     the release): (v*, d_i) = s_k (v_QP, d_QP).
// What of the paper's guarantee holds, and under which assumption:
//   - every (v*, d_i) is in the reshaped set (it is a cone in (v*, d_i): s_k
//     times a point of it is in it), so in the RP set P^s too
//     [proposition.calP_i.subset], with d_i = s_k d_QP. With ideal actuation
//     (v = v*) an agent inside D_s of a neighbour never moves towards it
//     (-phat^T v* + a^s d_i <= 0 with a^s >= 0 there), as under the paper's rule;
//   - the paper's margin against tracking error needs d_i >= delta/2; during
//     a ramp d_i = s_k d_QP is smaller, so with actuation dynamics safety
//     rests on the tracking error being small over the ramp (a longer ramp
//     means a smaller |dv*/dt|, hence a smaller IOS bound on |v - v*|, but a
//     reduced margin for longer). Not proved; the sweeps measure it;
//   - Lipschitz in time: between two updates without braking,
//       |v*_k - v*_{k-1}| <= |v_QP,k - v_QP,k-1| + (dt_control / ramp) |v_QP,k-1|,
//     and the release itself is a step of at most (dt_control / ramp) |v_QP,k|
//     from 0: the policy adds at most max |v_QP| / ramp (m/s^2) to the rate of
//     RPRF's own answer (Lipschitz in p and v^c), instead of the jump
//     |v_QP| / dt_control of releasing at once. A new braking answer is a jump
//     to 0, as under the paper's rule (it is the only safe answer then).
//
// Exact empty-set decision (RP). RP's rows are homogeneous in (v*, d_i) too:
// the feasible d_i are [0, delta] exactly when P_w = {w : -phat_j^T w + a^s_j
// <= 0} (the conventional filter's feasible set divided by delta) is
// non-empty, and {0} otherwise. After the QP, d_i <= kBrakingTol * delta
// counts as d_i = 0 (as for RPRF's braking); otherwise w = v*/d_i is checked
// against P_w (tolerance kPwWitnessTol max|a^s|) and, when it fails, P_w is
// decided by projecting -w / max|a^s| onto {phat_j^T y <= -a^s_j / max|a^s|}
// as above. When d_i = 0 the answer is the exact one for d_i = 0: v* the
// projection of v^c onto the cone
// {phat_j^T v >= 0} (status ok, active rows: the cone's rows j and row m).
// So RP answers d_i = 0 exactly where the conventional QP is infeasible
// (outside a band of ~1e-12 relative width where the two solves' rounding
// may differ). RP has no latch.
//
// Outcomes are statuses, never exceptions or NaNs:
//   ok          a solution was found;
//   infeasible  conventional QP only: v* = 0 and `conflict` names the rows;
//   braking     RPRF with d_i = 0 now or earlier: v* = 0;
//   singular    p_i coincides with a neighbour (|pt_ij| <= kSingularDistance):
//               v* = 0, `singular_neighbor` = j;
//   solver_failure  the QP hit its iteration limit (not seen in testing).
//
// Many agents: core/neighbor_culling.h hands each evaluation only the
// neighbours that can change its answer and proves (from the solution for RP
// and conventional, from bounds on phi_kj for RPRF) that the result is the one
// with every neighbour; the derivation is written there in this notation.
//
// Thread safety: a SafetyFilter is immutable after construction and may be
// shared by threads; FilterState (per agent) and FilterWorkspace (per thread)
// are not shared.
#ifndef SAFEQP_CORE_SAFETY_FILTER_H_
#define SAFEQP_CORE_SAFETY_FILTER_H_

#include <Eigen/Core>
#include <algorithm>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "safeqp/core/barrier.h"
#include "safeqp/core/enum_names.h"
#include "safeqp/core/positive_basis.h"
#include "safeqp/core/problem.h"
#include "safeqp/core/qp_solver.h"

namespace safeqp {

/// Largest position dimension.
constexpr int kMaxDim = 3;
/// Distance below which two positions are treated as coincident, m.
constexpr double kSingularDistance = 1e-12;
/// d_i <= kBrakingTol * delta counts as d_i = 0 (see file comment).
constexpr double kBrakingTol = 1e-9;
/// Relative tolerance for w = v*/d_i to witness P_w != {} (see file comment).
constexpr double kPwWitnessTol = 1e-12;

enum class FilterType : std::int8_t { kConventional, kRp, kRprf };
enum class FilterStatus : std::int8_t {
  kOk = 0,
  kInfeasible = 1,
  kBraking = 2,
  kSingular = 3,
  kSolverFailure = 4,
};
/// Names as files and outputs spell them: "conventional", "rp", "rprf".
const EnumNames<FilterType>& FilterTypeNames();
/// "ok", "infeasible", "braking", "singular", "solver_failure".
const EnumNames<FilterStatus>& FilterStatusNames();
const char* ToString(FilterType t);
const char* ToString(FilterStatus s);

/// phi_kj = K a - sat(c_K (c_A - K)) (K a + cp) of [eq.chi.A_ia_i] with
/// K = K_kj, a = a^s_j, cp = c_P / delta. The one definition used by the RPRF
/// filter and by the exact culling (core/neighbor_culling.h), so both compute
/// the same bits.
inline double ReshapingTerm(double K, double a, double c_A, double c_K, double cp) {
  const double Ka = K * a;
  const double sat = std::min(std::max(c_K * (c_A - K), 0.0), 1.0);
  return Ka - sat * (Ka + cp);
}

/// How A^r is built.
enum class BasisType : std::int8_t { kPolygon, kFibonacci, kExplicit };
/// "polygon", "fibonacci", "explicit".
const EnumNames<BasisType>& BasisTypeNames();
const char* ToString(BasisType t);

/// What happens after RPRF brakes (see the file comment).
enum class BrakingRelease : std::int8_t { kLatch, kWhenFeasible };
/// "latch", "when_feasible".
const EnumNames<BrakingRelease>& BrakingReleaseNames();
const char* ToString(BrakingRelease r);

/// The braking release policy of an RPRF filter. Plain value type; the
/// default is the paper's rule (latch).
struct BrakingPolicy {
  BrakingRelease release = BrakingRelease::kLatch;
  double ramp = 1.0;     ///< s; > 0: time to scale v* from 0 back to the QP's answer.
  double margin = 0.05;  ///< m/s; >= 0: slack of every reshaped row at d_i = delta to release.
  /// s; the control period dt_control the ramp advances by per evaluation
  /// (the scenario loader sets it from simulation.dt_control); > 0 unless latch.
  double control_period = 0.0;
};

/// A^r as built for one basis configuration, with its CheckPositiveBasis
/// result. Immutable; shared by every filter and validation of that
/// configuration (FilterParams::CheckedBasisFor).
struct CheckedBasis {
  PositiveBasis basis;
  BasisCheck check;
};

/// Parameters of one filter. Plain value type with the paper's Sec. VI-B defaults.
struct FilterParams {
  std::string name = "filter";  ///< Label in outputs.
  FilterType type = FilterType::kRprf;
  /// In a scenario: a copy of its `safety`, the one owner, made by the
  /// loader. A copy because FilterParams is complete on its own: filters are
  /// built without a scenario (replay's onboard filter, bench, tests), and a
  /// SafetyFilter keeps its parameters by value, outliving the scenario it was
  /// made from (sweep runs, the Python module). Scenario::Validate checks the
  /// barrier once, as `safety`, and that each filter's copy is the same
  /// (ValidateOwn leaves it out); Create's Validate is the guard for parameters
  /// that do not come from a validated scenario.
  BarrierParams barrier;
  double delta = 100.0;  ///< Upper bound of d_i (RP, RPRF); > 0.
  // RPRF only.
  BasisType basis = BasisType::kPolygon;
  int n_p = 11;                           ///< Rows of A^r (polygon: odd >= 5; fibonacci: >= 13).
  Eigen::MatrixXd basis_rows;             ///< Explicit A^r (n_p x n).
  double c_A = 0.0;                       ///< Explicit basis only; in (0, 1).
  double c_K = 1.0;                       ///< > 0; the paper's theory asks c_K >= 1/c_A.
  double c_P = 2.0 * 1.4142135623730951;  ///< > 0.
  BrakingPolicy braking;                  ///< RPRF only; "braking.*" paths.

  /// Every problem with the parameters for positions of dimension `dim`:
  /// barrier.Validate() (paths "D", "mu.k", ...), then ValidateOwn(dim).
  Problems Validate(int dim) const;
  /// Every problem with the filter's own parameters, `barrier` left out (paths
  /// relative to the filter: "delta", "basis.n_p", ...). For RPRF this checks
  /// A^r (CheckedBasisFor); c_K < 1/c_A is a warning.
  Problems ValidateOwn(int dim) const;
  /// A^r and c_A as configured for positions of dimension `dim`: empty (no
  /// rows, c_A = 0) when the basis type does not fit `dim` (polygon: 2,
  /// fibonacci: 3, explicit: rows of dim entries). Builds it each call.
  PositiveBasis MakeBasis(int dim) const;
  /// MakeBasis(dim) with its CheckPositiveBasis result, built once per
  /// configuration (basis, n_p, basis_rows, c_A, dim) and shared: a small
  /// process-wide cache (thread-safe) keeps the latest ones, so validating
  /// and creating the filters of a scenario, or of every run of a sweep,
  /// builds and checks each A^r once.
  std::shared_ptr<const CheckedBasis> CheckedBasisFor(int dim) const;
};

/// Per-agent mutable state carried between control updates.
struct FilterState {
  bool braked = false;  ///< RPRF braking latch (release = latch).
  bool held = false;    ///< RPRF braking hold (release = when_feasible).
  double ramp = 1.0;    ///< Scale s_k of the release ramp (1: no ramp under way).
  ActiveSet warm;       ///< Active set of the previous solve.
  void Reset() { *this = FilterState(); }
};

/// Output of one evaluation.
struct FilterResult {
  FilterStatus status = FilterStatus::kOk;
  Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxDim, 1> v_star;  ///< n entries, m/s.
  double d = 0.0;        ///< d_i in [0, delta] exactly (0 for the conventional filter).
  ActiveSet active;      ///< Active QP rows (numbering in the file comment).
  ConflictSet conflict;  ///< Infeasible conventional QP: conflicting rows.
  int iterations = 0;    ///< QP add/drop steps.
  int singular_neighbor = -1;
};

/// Scratch buffers for evaluations; sized once, never reallocated by Evaluate.
class FilterWorkspace {
 public:
  /// Capacity for up to `max_neighbors` neighbours and `max_basis_rows` rows of A^r.
  FilterWorkspace(int max_neighbors, int max_basis_rows);
  int max_neighbors() const { return max_neighbors_; }
  int max_basis_rows() const { return max_basis_rows_; }

  // Filled by the last Evaluate (valid for its m / n_p):
  std::vector<double> G;     ///< QP rows, row-major, stride n+1 (n for conventional).
  std::vector<double> h;     ///< QP right-hand sides.
  std::vector<double> phat;  ///< Unit vectors phat_ij, m x n row-major.
  std::vector<double> a_s;   ///< a^s_j (RP, RPRF) or a^o_j (conventional).
  std::vector<double> a_r;   ///< a^r_k (RPRF).
  std::vector<double> pw_h;  ///< Scratch of the P_w decisions (max(n_p, m) entries).
  int rows = 0;              ///< Number of QP rows used.

 private:
  int max_neighbors_;
  int max_basis_rows_;
};

/// One safety filter. Create with SafetyFilter::Create.
class SafetyFilter {
 public:
  virtual ~SafetyFilter() = default;

  /// Builds the filter for positions of dimension `dim` (2 or 3). `params`
  /// must have passed Validate(dim); returns null otherwise.
  static std::unique_ptr<SafetyFilter> Create(const FilterParams& params, int dim);

  /// Evaluates v* for the agent at `p_i` (dim entries) with `m` neighbours at
  /// `neighbors` (m x dim, row-major) and command `v_c` (dim entries).
  /// Requires m <= ws->max_neighbors(). Never allocates or throws.
  virtual void Evaluate(const double* p_i, const double* neighbors, int m, const double* v_c,
                        FilterState* state, FilterWorkspace* ws, FilterResult* out) const = 0;

  /// RPRF: Evaluate with a^r (n_p entries, [eq.reshapedfeasibleset.api])
  /// already computed over a non-empty, non-singular neighbour set by
  /// ReshapingTerm (core/neighbor_culling.h does); the same result bits as
  /// Evaluate on those neighbours. Other filters: status solver_failure.
  virtual void EvaluateReshaped(const double* a_r, const double* v_c, FilterState* state,
                                FilterWorkspace* ws, FilterResult* out) const;

  const FilterParams& params() const { return params_; }
  int dim() const { return dim_; }
  /// Number of QP decision variables (dim or dim + 1).
  int num_vars() const { return params_.type == FilterType::kConventional ? dim_ : dim_ + 1; }
  /// A^r (RPRF; empty otherwise).
  const PositiveBasis& basis() const { return *basis_view_; }
  /// A^r as a row-major n_p x dim array (RPRF; null otherwise).
  const double* rows_major() const { return rows_.empty() ? nullptr : rows_.data(); }

 protected:
  /// `basis`: A^r as CheckedBasisFor(dim) gives it (RPRF; null otherwise).
  SafetyFilter(const FilterParams& params, int dim, std::shared_ptr<const CheckedBasis> basis);
  /// Fills ws->phat and ws->a_s (scaled by 1/scale); returns the index of a
  /// coincident neighbour or -1.
  int Geometry(const double* p_i, const double* neighbors, int m, double scale,
               FilterWorkspace* ws) const;

  FilterParams params_;
  int dim_;
  std::shared_ptr<const CheckedBasis> basis_;  ///< Null unless RPRF.
  const PositiveBasis* basis_view_;            ///< &basis_->basis, or an empty basis.
  std::vector<double> rows_;                   ///< basis().rows, row-major.
};

}  // namespace safeqp

#endif  // SAFEQP_CORE_SAFETY_FILTER_H_
