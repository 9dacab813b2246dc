#include "safeqp/core/safety_filter.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>
#include <sstream>
#include <utility>

namespace safeqp {

const EnumNames<FilterType>& FilterTypeNames() {
  static const EnumNames<FilterType> names = {{"conventional", FilterType::kConventional},
                                              {"rp", FilterType::kRp},
                                              {"rprf", FilterType::kRprf}};
  return names;
}

const EnumNames<FilterStatus>& FilterStatusNames() {
  static const EnumNames<FilterStatus> names = {{"ok", FilterStatus::kOk},
                                                {"infeasible", FilterStatus::kInfeasible},
                                                {"braking", FilterStatus::kBraking},
                                                {"singular", FilterStatus::kSingular},
                                                {"solver_failure", FilterStatus::kSolverFailure}};
  return names;
}

const EnumNames<BasisType>& BasisTypeNames() {
  static const EnumNames<BasisType> names = {{"polygon", BasisType::kPolygon},
                                             {"fibonacci", BasisType::kFibonacci},
                                             {"explicit", BasisType::kExplicit}};
  return names;
}

const EnumNames<BrakingRelease>& BrakingReleaseNames() {
  static const EnumNames<BrakingRelease> names = {{"latch", BrakingRelease::kLatch},
                                                  {"when_feasible", BrakingRelease::kWhenFeasible}};
  return names;
}

const char* ToString(FilterType t) { return EnumToString(FilterTypeNames(), t); }

const char* ToString(FilterStatus s) { return EnumToString(FilterStatusNames(), s); }

const char* ToString(BasisType t) { return EnumToString(BasisTypeNames(), t); }

const char* ToString(BrakingRelease r) { return EnumToString(BrakingReleaseNames(), r); }

PositiveBasis FilterParams::MakeBasis(int dim) const {
  switch (basis) {
    case BasisType::kPolygon:
      if (dim == 2) return RegularPolygonBasis(n_p);
      break;
    case BasisType::kFibonacci:
      if (dim == 3) return FibonacciSphereBasis(n_p);
      break;
    case BasisType::kExplicit:
      if (basis_rows.cols() == dim) {
        PositiveBasis b;
        b.rows = basis_rows;
        b.c_A = c_A;
        return b;
      }
      break;
  }
  return {};
}

namespace {

/// What a built A^r depends on (FilterParams::MakeBasis).
struct BasisKey {
  BasisType type;
  int dim;
  int n_p;               // polygon, fibonacci
  Eigen::MatrixXd rows;  // explicit
  double c_A;            // explicit
  BasisKey(const FilterParams& p, int d)
      : type(p.basis),
        dim(d),
        n_p(p.basis == BasisType::kExplicit ? 0 : p.n_p),
        rows(p.basis == BasisType::kExplicit ? p.basis_rows : Eigen::MatrixXd()),
        c_A(p.basis == BasisType::kExplicit ? p.c_A : 0.0) {}
  // Exact comparison (a NaN entry never matches: such a basis is rebuilt).
  bool operator==(const BasisKey& o) const {
    return type == o.type && dim == o.dim && n_p == o.n_p && c_A == o.c_A &&
           rows.rows() == o.rows.rows() && rows.cols() == o.rows.cols() && rows == o.rows;
  }
};

/// The latest bases built, newest last; at most kBasisCacheSize of them.
constexpr std::size_t kBasisCacheSize = 16;
std::mutex basis_cache_mutex;
std::vector<std::pair<BasisKey, std::shared_ptr<const CheckedBasis>>>& BasisCache() {
  static std::vector<std::pair<BasisKey, std::shared_ptr<const CheckedBasis>>> cache;
  return cache;
}

}  // namespace

std::shared_ptr<const CheckedBasis> FilterParams::CheckedBasisFor(int dim) const {
  BasisKey key(*this, dim);
  {
    std::lock_guard<std::mutex> lock(basis_cache_mutex);
    for (const auto& [k, b] : BasisCache()) {
      if (k == key) return b;
    }
  }
  // Built outside the lock (CheckPositiveBasis may take a while); two threads
  // racing on one configuration build the same bits twice, harmlessly.
  auto built = std::make_shared<CheckedBasis>();
  built->basis = MakeBasis(dim);
  built->check = CheckPositiveBasis(built->basis.rows, built->basis.c_A);
  std::lock_guard<std::mutex> lock(basis_cache_mutex);
  auto& cache = BasisCache();
  if (cache.size() >= kBasisCacheSize) cache.erase(cache.begin());
  cache.emplace_back(std::move(key), built);
  return built;
}

Problems FilterParams::Validate(int dim) const {
  if (dim != 2 && dim != 3) return ValidateOwn(dim);  // the dimension problem alone
  Problems out = barrier.Validate();
  const Problems own = ValidateOwn(dim);
  out.insert(out.end(), own.begin(), own.end());
  return out;
}

Problems FilterParams::ValidateOwn(int dim) const {
  Problems out;
  if (dim != 2 && dim != 3) {
    out.push_back({"", "position dimension must be 2 or 3 (got " + std::to_string(dim) + ")"});
    return out;
  }
  if (type == FilterType::kConventional) return out;
  if (!std::isfinite(delta) || delta <= 0) {
    out.push_back({"delta", "must be a finite number > 0 (got " + ProblemNumber(delta) + ")"});
  }
  if (type != FilterType::kRprf) return out;
  if (!std::isfinite(c_P) || c_P <= 0) {
    out.push_back({"c_P", "must be a finite number > 0 (got " + ProblemNumber(c_P) + ")"});
  }
  if (!std::isfinite(c_K) || c_K <= 0) {
    out.push_back({"c_K", "must be a finite number > 0 (got " + ProblemNumber(c_K) + ")"});
  }
  if (!std::isfinite(braking.ramp) || braking.ramp <= 0) {
    out.push_back({"braking.ramp",
                   "must be a finite number > 0 (s; got " + ProblemNumber(braking.ramp) + ")"});
  }
  if (!std::isfinite(braking.margin) || braking.margin < 0) {
    out.push_back({"braking.margin", "must be a finite number >= 0 (m/s; got " +
                                         ProblemNumber(braking.margin) + ")"});
  }
  if (braking.release != BrakingRelease::kLatch &&
      (!std::isfinite(braking.control_period) || braking.control_period <= 0)) {
    out.push_back({"braking.release", "needs the control period (simulation.dt_control) > 0"});
  }
  bool basis_ok = true;
  switch (basis) {
    case BasisType::kPolygon:
      if (dim != 2) {
        out.push_back({"basis.type", "polygon is a 2-D basis; for 3-D use fibonacci or explicit"});
        basis_ok = false;
      } else if (n_p < 5 || n_p % 2 == 0) {
        out.push_back({"basis.n_p", "must be an odd integer >= 5 (got " + std::to_string(n_p) +
                                        "); an even polygon has antiparallel rows"});
        basis_ok = false;
      }
      break;
    case BasisType::kFibonacci:
      if (dim != 3) {
        out.push_back({"basis.type", "fibonacci is a 3-D basis; for 2-D use polygon or explicit"});
        basis_ok = false;
      } else if (n_p < 13 || n_p > 400) {
        out.push_back({"basis.n_p", "must be an integer in [13, 400] for fibonacci (got " +
                                        std::to_string(n_p) + ")"});
        basis_ok = false;
      }
      break;
    case BasisType::kExplicit:
      if (basis_rows.cols() != dim) {
        out.push_back({"basis.rows", "rows must have " + std::to_string(dim) +
                                         " entries, the position dimension (got " +
                                         std::to_string(basis_rows.cols()) + ")"});
        basis_ok = false;
      }
      break;
  }
  if (!basis_ok) return out;
  const std::shared_ptr<const CheckedBasis> built = CheckedBasisFor(dim);
  const BasisCheck& check = built->check;
  const double built_c_A = built->basis.c_A;
  for (const std::string& f : check.failures) out.push_back({"basis", f});
  if (check.ok && std::isfinite(c_K) && c_K > 0 && c_K < 1.0 / built_c_A) {
    out.push_back({"c_K",
                   "c_K = " + ProblemNumber(c_K) +
                       " is below 1/c_A = " + ProblemNumber(1.0 / built_c_A) +
                       ", which the paper's analysis assumes (its own experiments use c_K = 1)",
                   true});
  }
  return out;
}

FilterWorkspace::FilterWorkspace(int max_neighbors, int max_basis_rows)
    : max_neighbors_(std::max(max_neighbors, 0)), max_basis_rows_(std::max(max_basis_rows, 0)) {
  const int rows = std::max(max_neighbors_, max_basis_rows_) + 2;
  G.assign(static_cast<size_t>(rows) * (kMaxDim + 1), 0.0);
  h.assign(rows, 0.0);
  phat.assign(static_cast<size_t>(max_neighbors_) * kMaxDim, 0.0);
  a_s.assign(max_neighbors_, 0.0);
  a_r.assign(max_basis_rows_, 0.0);
  pw_h.assign(std::max(max_neighbors_, max_basis_rows_), 0.0);
}

SafetyFilter::SafetyFilter(const FilterParams& params, int dim,
                           std::shared_ptr<const CheckedBasis> basis)
    : params_(params), dim_(dim), basis_(std::move(basis)) {
  static const PositiveBasis kNoBasis;
  basis_view_ = basis_ ? &basis_->basis : &kNoBasis;
  const Eigen::MatrixXd& A = basis_view_->rows;
  const int n_p = static_cast<int>(A.rows());
  rows_.resize(static_cast<size_t>(n_p) * dim);
  for (int k = 0; k < n_p; ++k) {
    for (int a = 0; a < dim; ++a) rows_[k * dim + a] = A(k, a);
  }
}

void SafetyFilter::EvaluateReshaped(const double*, const double*, FilterState*, FilterWorkspace*,
                                    FilterResult* out) const {
  out->v_star.setZero(dim_);
  out->d = 0.0;
  out->active.size = 0;
  out->conflict.size = 0;
  out->iterations = 0;
  out->singular_neighbor = -1;
  out->status = FilterStatus::kSolverFailure;  // not an RPRF filter
}

int SafetyFilter::Geometry(const double* p_i, const double* neighbors, int m, double scale,
                           FilterWorkspace* ws) const {
  const int n = dim_;
  const double inv_scale = 1.0 / scale;
  for (int j = 0; j < m; ++j) {
    double pt[kMaxDim];
    double d2 = 0.0;
    for (int a = 0; a < n; ++a) {
      pt[a] = p_i[a] - neighbors[j * n + a];
      d2 += pt[a] * pt[a];
    }
    const double dist = std::sqrt(d2);
    if (!(dist > kSingularDistance)) return j;
    const double inv = 1.0 / dist;
    for (int a = 0; a < n; ++a) ws->phat[j * n + a] = pt[a] * inv;
    ws->a_s[j] = params_.barrier.Offset(dist) * inv_scale;
  }
  return -1;
}

namespace {

void SetZero(int n, FilterResult* out) {
  out->v_star.setZero(n);
  out->d = 0.0;
  out->active.size = 0;
  out->conflict.size = 0;
  out->iterations = 0;
  out->singular_neighbor = -1;
}

// Appends the bound rows 0 <= d <= delta for decision [v; d] (nv = n + 1).
void AppendBounds(int n, double delta, int row, FilterWorkspace* ws) {
  const int nv = n + 1;
  double* g = ws->G.data() + row * nv;
  for (int a = 0; a < nv; ++a) g[a] = 0.0;
  g[n] = -1.0;
  ws->h[row] = 0.0;
  g += nv;
  for (int a = 0; a < nv; ++a) g[a] = 0.0;
  g[n] = 1.0;
  ws->h[row + 1] = delta;
}

class ConventionalFilter final : public SafetyFilter {
 public:
  ConventionalFilter(const FilterParams& p, int dim) : SafetyFilter(p, dim, nullptr) {}

  void Evaluate(const double* p_i, const double* neighbors, int m, const double* v_c,
                FilterState* state, FilterWorkspace* ws, FilterResult* out) const override {
    const int n = dim_;
    SetZero(n, out);
    const int sing = Geometry(p_i, neighbors, m, 1.0, ws);
    if (sing >= 0) {
      out->status = FilterStatus::kSingular;
      out->singular_neighbor = sing;
      return;
    }
    for (int j = 0; j < m; ++j) {
      for (int a = 0; a < n; ++a) ws->G[j * n + a] = -ws->phat[j * n + a];
      ws->h[j] = -ws->a_s[j];
    }
    ws->rows = m;
    QpResult r;
    SolveQp(n, m, ws->G.data(), ws->h.data(), v_c, &state->warm, &r);
    out->iterations = r.iterations;
    if (r.status == QpStatus::kOptimal) {
      out->status = FilterStatus::kOk;
      for (int a = 0; a < n; ++a) out->v_star[a] = r.x[a];
      out->active = r.active;
      state->warm = r.active;
    } else if (r.status == QpStatus::kInfeasible) {
      out->status = FilterStatus::kInfeasible;
      out->conflict = r.conflict;
    } else {
      out->status = FilterStatus::kSolverFailure;
    }
  }
};

class RpFilter final : public SafetyFilter {
 public:
  RpFilter(const FilterParams& p, int dim) : SafetyFilter(p, dim, nullptr) {}

  void Evaluate(const double* p_i, const double* neighbors, int m, const double* v_c,
                FilterState* state, FilterWorkspace* ws, FilterResult* out) const override {
    const int n = dim_;
    const int nv = n + 1;
    const double delta = params_.delta;
    SetZero(n, out);
    const int sing = Geometry(p_i, neighbors, m, delta, ws);
    if (sing >= 0) {
      out->status = FilterStatus::kSingular;
      out->singular_neighbor = sing;
      return;
    }
    double as_max_abs = 0.0;
    for (int j = 0; j < m; ++j) {
      double* g = ws->G.data() + j * nv;
      for (int a = 0; a < n; ++a) g[a] = -ws->phat[j * n + a];
      g[n] = ws->a_s[j];
      ws->h[j] = 0.0;
      as_max_abs = std::max(as_max_abs, std::fabs(ws->a_s[j]));
    }
    AppendBounds(n, delta, m, ws);
    ws->rows = m + 2;
    double q[kMaxQpVars];
    for (int a = 0; a < n; ++a) q[a] = v_c[a];
    q[n] = delta;
    QpResult r;
    SolveQp(nv, m + 2, ws->G.data(), ws->h.data(), q, &state->warm, &r);
    out->iterations = r.iterations;
    if (r.status != QpStatus::kOptimal) {
      out->status = FilterStatus::kSolverFailure;
      return;
    }
    state->warm = r.active;
    const double d = r.x[n];
    // d_i <= kBrakingTol delta counts as d_i = 0 (as RPRF's braking).
    const bool d_zero = !(d > kBrakingTol * delta) ||
                        (as_max_abs > 0.0 && PwEmpty(r.x.data(), 1.0 / d, m, as_max_abs, ws));
    if (m > 0 && d_zero) {
      // P_w is empty: the feasible d_i are {0}, and v* is the projection of
      // v^c onto the cone {phat_j^T v >= 0} (written for v' = -v as
      // phat_j^T v' <= 0, q = -v^c, so the rows are ws->phat as stored).
      double* zero = ws->pw_h.data();
      for (int j = 0; j < m; ++j) zero[j] = 0.0;
      double q_neg[kMaxQpVars];
      for (int a = 0; a < n; ++a) q_neg[a] = -v_c[a];
      // Warm-started from the QP's neighbour rows, so the rows enter in the
      // same order whichever neighbours are present (culling stays bitwise).
      ActiveSet cone_warm;
      for (int k = 0; k < r.active.size; ++k) {
        if (r.active.index[k] < m) cone_warm.index[cone_warm.size++] = r.active.index[k];
      }
      QpResult c;
      SolveQp(n, m, ws->phat.data(), zero, q_neg, &cone_warm, &c);
      out->iterations += c.iterations;
      if (c.status != QpStatus::kOptimal) {
        out->status = FilterStatus::kSolverFailure;
        return;
      }
      out->status = FilterStatus::kOk;
      for (int a = 0; a < n; ++a) out->v_star[a] = -c.x[a];
      out->d = 0.0;
      out->active = c.active;  // neighbour rows j, then row m: d_i >= 0
      if (out->active.size < kMaxQpVars) out->active.index[out->active.size++] = m;
      state->warm = out->active;
      return;
    }
    out->status = FilterStatus::kOk;
    for (int a = 0; a < n; ++a) out->v_star[a] = r.x[a];
    out->d = std::clamp(d, 0.0, delta);  // The solver meets the bounds to ~1e-14.
    out->active = r.active;
  }

 private:
  // True when P_w = {w : -phat_j^T w + a^s_j <= 0} is empty, decided as for
  // RPRF (file comment): w = v* / d_i (v* = x[0..n), inv_d = 1 / d_i) is
  // checked first; only when it does not witness P_w != {} within
  // kPwWitnessTol max|a^s| is the projection of -w / s onto
  // {phat_j^T y <= -a^s_j / s}, s = max|a^s|, solved (ws->phat as rows,
  // ws->pw_h as right-hand sides).
  bool PwEmpty(const double* x, double inv_d, int m, double as_max_abs, FilterWorkspace* ws) const {
    const int n = dim_;
    double worst = -std::numeric_limits<double>::infinity();
    for (int j = 0; j < m; ++j) {
      const double* ph = ws->phat.data() + j * n;
      double s = ws->a_s[j];
      for (int a = 0; a < n; ++a) s -= ph[a] * x[a] * inv_d;
      worst = std::max(worst, s);
    }
    if (!(worst > kPwWitnessTol * as_max_abs)) return false;
    const double inv_s = 1.0 / as_max_abs;
    for (int j = 0; j < m; ++j) ws->pw_h[j] = -ws->a_s[j] * inv_s;
    double y[kMaxQpVars];
    for (int a = 0; a < n; ++a) y[a] = -x[a] * inv_d * inv_s;
    QpResult pw;
    SolveQp(n, m, ws->phat.data(), ws->pw_h.data(), y, nullptr, &pw);
    return pw.status == QpStatus::kInfeasible;
  }
};

// a^r_k = max_j phi_kj with K_kj = A^r_k . (-phat_j) for k = 0..n_p-1
// [eq.chi.A_ia_i, eq.reshapedfeasibleset.api]; writes ws->a_r and the QP rows
// [A^r_k, a^r_k] (h = 0) and returns max_k |a^r_k|. Dim is a template
// parameter so the inner products unroll.
template <int Dim>
double BuildReshapedRows(int n_p, int m, const double* rows, double c_A, double ck, double cp,
                         FilterWorkspace* ws) {
  constexpr int nv = Dim + 1;
  const double* phat = ws->phat.data();
  const double* a_s = ws->a_s.data();
  double ar_max_abs = 0.0;
  for (int k = 0; k < n_p; ++k) {
    const double* ak = rows + k * Dim;
    double best = -std::numeric_limits<double>::infinity();
    for (int j = 0; j < m; ++j) {
      const double* ph = phat + j * Dim;
      double K = 0.0;
      for (int a = 0; a < Dim; ++a) K -= ak[a] * ph[a];
      best = std::max(best, ReshapingTerm(K, a_s[j], c_A, ck, cp));
    }
    ws->a_r[k] = best;
    ar_max_abs = std::max(ar_max_abs, std::fabs(best));
    double* g = ws->G.data() + k * nv;
    for (int a = 0; a < Dim; ++a) g[a] = ak[a];
    g[Dim] = best;
    ws->h[k] = 0.0;
  }
  return ar_max_abs;
}

class RprfFilter final : public SafetyFilter {
 public:
  RprfFilter(const FilterParams& p, int dim, std::shared_ptr<const CheckedBasis> basis)
      : SafetyFilter(p, dim, std::move(basis)) {
    c_A_ = this->basis().c_A;
    n_p_ = static_cast<int>(this->basis().rows.rows());
  }

  void Evaluate(const double* p_i, const double* neighbors, int m, const double* v_c,
                FilterState* state, FilterWorkspace* ws, FilterResult* out) const override {
    const int n = dim_;
    const double delta = params_.delta;
    SetZero(n, out);
    if (state->braked) {
      out->status = FilterStatus::kBraking;
      return;
    }
    const int sing = Geometry(p_i, neighbors, m, delta, ws);
    if (sing >= 0) {
      out->status = FilterStatus::kSingular;
      out->singular_neighbor = sing;
      Release(false, state, ws, out);
      return;
    }
    double q[kMaxQpVars];
    for (int a = 0; a < n; ++a) q[a] = v_c[a];
    q[n] = delta;
    if (m == 0) {
      // No neighbour: a^r is a maximum over an empty set and imposes nothing.
      out->status = FilterStatus::kOk;
      for (int a = 0; a < n; ++a) out->v_star[a] = v_c[a];
      out->d = delta;
      ws->rows = 0;
      Release(false, state, ws, out);
      return;
    }
    const double cp = params_.c_P / delta;
    const double ar_max_abs =
        n == 2 ? BuildReshapedRows<2>(n_p_, m, rows_.data(), c_A_, params_.c_K, cp, ws)
               : BuildReshapedRows<3>(n_p_, m, rows_.data(), c_A_, params_.c_K, cp, ws);
    Solve(q, ar_max_abs, state, ws, out);
  }

  void EvaluateReshaped(const double* a_r, const double* v_c, FilterState* state,
                        FilterWorkspace* ws, FilterResult* out) const override {
    const int n = dim_;
    const int nv = n + 1;
    SetZero(n, out);
    if (state->braked) {
      out->status = FilterStatus::kBraking;
      return;
    }
    double ar_max_abs = 0.0;
    for (int k = 0; k < n_p_; ++k) {
      ws->a_r[k] = a_r[k];
      ar_max_abs = std::max(ar_max_abs, std::fabs(a_r[k]));
      double* g = ws->G.data() + k * nv;
      for (int a = 0; a < n; ++a) g[a] = rows_[k * n + a];
      g[n] = a_r[k];
      ws->h[k] = 0.0;
    }
    double q[kMaxQpVars];
    for (int a = 0; a < n; ++a) q[a] = v_c[a];
    q[n] = params_.delta;
    Solve(q, ar_max_abs, state, ws, out);
  }

 private:
  // The QP over the rows [A^r_k, a^r_k] in ws (a^r in ws->a_r) and the braking decision.
  void Solve(const double* q, double ar_max_abs, FilterState* state, FilterWorkspace* ws,
             FilterResult* out) const {
    const int n = dim_;
    const int nv = n + 1;
    const double delta = params_.delta;
    AppendBounds(n, delta, n_p_, ws);
    ws->rows = n_p_ + 2;
    QpResult r;
    SolveQp(nv, n_p_ + 2, ws->G.data(), ws->h.data(), q, &state->warm, &r);
    out->iterations = r.iterations;
    if (r.status != QpStatus::kOptimal) {
      out->status = FilterStatus::kSolverFailure;
      return;
    }
    const double d = r.x[n];
    bool brake = !(d > kBrakingTol * delta);
    if (!brake && ar_max_abs > 0.0) {
      // Does w = v*/d witness P_w = {A^r w <= -a^r} != {} (in its own units)?
      const double inv_d = 1.0 / d;
      double worst = -std::numeric_limits<double>::infinity();
      for (int k = 0; k < n_p_; ++k) {
        const double* ak = rows_.data() + k * n;
        double s = ws->a_r[k];
        for (int a = 0; a < n; ++a) s += ak[a] * r.x[a] * inv_d;
        worst = std::max(worst, s);
      }
      if (worst > kPwWitnessTol * ar_max_abs) {
        // No: decide P_w itself. Projecting y = w / s onto
        // {A^r y <= -a^r / s}, s = max|a^r|, puts the solver's tolerance at
        // ~1e-12 of the scale of a^r; infeasible means P_w is empty.
        const double inv_s = 1.0 / ar_max_abs;
        for (int k = 0; k < n_p_; ++k) ws->pw_h[k] = -ws->a_r[k] * inv_s;
        double y[kMaxQpVars];
        for (int a = 0; a < n; ++a) y[a] = r.x[a] * inv_d * inv_s;
        QpResult pw;
        SolveQp(n, n_p_, rows_.data(), ws->pw_h.data(), y, nullptr, &pw);
        brake = pw.status == QpStatus::kInfeasible;
      }
    }
    state->warm = r.active;
    if (brake) {
      out->status = FilterStatus::kBraking;
      state->braked = params_.braking.release == BrakingRelease::kLatch;
      Release(true, state, ws, out);
      return;
    }
    out->status = FilterStatus::kOk;
    for (int a = 0; a < n; ++a) out->v_star[a] = r.x[a];
    out->d = std::min(d, delta);  // d > 0 here; the solver meets d <= delta to ~1e-14.
    out->active = r.active;
    Release(true, state, ws, out);
  }

  // The release policy (file comment) on the answer in *out; `reshaped`: ws
  // holds a^r of this evaluation (false: no neighbour, or singular).
  void Release(bool reshaped, FilterState* state, FilterWorkspace* ws, FilterResult* out) const {
    const BrakingPolicy& b = params_.braking;
    if (b.release == BrakingRelease::kLatch) return;
    if (out->status == FilterStatus::kBraking) {
      state->held = true;
      state->ramp = 0.0;
      return;
    }
    if (out->status != FilterStatus::kOk) {  // singular, solver failure: v* = 0
      state->ramp = 0.0;
      return;
    }
    if (state->held) {
      if (reshaped && !HasMargin(ws)) {
        const int iterations = out->iterations;
        SetZero(dim_, out);
        out->iterations = iterations;
        out->status = FilterStatus::kBraking;
        return;
      }
      state->held = false;
      state->ramp = 0.0;
    }
    if (state->ramp >= 1.0) return;
    state->ramp = std::min(1.0, state->ramp + b.control_period / b.ramp);
    const double s = state->ramp;
    for (int a = 0; a < dim_; ++a) out->v_star[a] *= s;
    out->d *= s;
  }

  // Is {w : A^r w <= -(a^r + margin / delta)} non-empty (a^r in ws->a_r)?
  // Projection of 0 onto it in units of its largest right-hand side, as the
  // braking decision decides P_w.
  bool HasMargin(FilterWorkspace* ws) const {
    const double shift = params_.braking.margin / params_.delta;
    double scale = 0.0;
    for (int k = 0; k < n_p_; ++k) scale = std::max(scale, std::fabs(ws->a_r[k] + shift));
    if (scale == 0.0) return true;  // w = 0 meets every row
    for (int k = 0; k < n_p_; ++k) ws->pw_h[k] = -(ws->a_r[k] + shift) / scale;
    double y[kMaxQpVars] = {0.0, 0.0, 0.0, 0.0};
    QpResult pw;
    SolveQp(dim_, n_p_, rows_.data(), ws->pw_h.data(), y, nullptr, &pw);
    return pw.status == QpStatus::kOptimal;
  }

  double c_A_ = 0.0;
  int n_p_ = 0;
};

}  // namespace

std::unique_ptr<SafetyFilter> SafetyFilter::Create(const FilterParams& params, int dim) {
  if (HasErrors(params.Validate(dim))) return nullptr;
  switch (params.type) {
    case FilterType::kConventional:
      return std::make_unique<ConventionalFilter>(params, dim);
    case FilterType::kRp:
      return std::make_unique<RpFilter>(params, dim);
    case FilterType::kRprf:
      // The basis Validate checked (the same shared object).
      return std::make_unique<RprfFilter>(params, dim, params.CheckedBasisFor(dim));
  }
  return nullptr;
}

}  // namespace safeqp
