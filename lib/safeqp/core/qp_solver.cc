#include "safeqp/core/qp_solver.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

namespace safeqp {

const char* ToString(QpStatus status) {
  switch (status) {
    case QpStatus::kOptimal:
      return "optimal";
    case QpStatus::kInfeasible:
      return "infeasible";
    case QpStatus::kMaxIterations:
      return "max_iterations";
    case QpStatus::kInvalidInput:
      return "invalid_input";
  }
  return "unknown";
}

namespace {

// True when v[0..n) has no inf or NaN. A value is non-finite exactly when its
// exponent bits are all ones, and then adding 1 to the exponent field carries
// into the sign bit: integer adds and ORs the compiler vectorises (a running
// floating-point sum would be a serial chain as long as the input).
inline bool AllFinite(const double* v, long n) {
  constexpr std::uint64_t kExp = 0x7ff0000000000000ULL;
  constexpr std::uint64_t kOne = 0x0010000000000000ULL;
  std::uint64_t carry = 0;
  for (long k = 0; k < n; ++k) {
    std::uint64_t b;
    std::memcpy(&b, v + k, sizeof b);
    carry |= (b & kExp) + kOne;
  }
  return (carry >> 63) == 0;
}

// True when some non-zero |v[k]| lies outside [2^-100, 2^101): then a row
// may be out of RowExp's range and the scan judges every row scaled. An inf
// or NaN entry counts as outside (its exponent field is all ones), so false
// also means every entry is finite. Integer adds, shifts and ORs on the
// exponent bits e (biased, 0 .. 2047), which the compiler vectorises like
// AllFinite (64-bit compares would need SSE4.2): e > 1123 carries e + 924
// into bit 11, e < 923 wraps e - 923 into bit 63, and a != 0 (a = |v| as
// bits, below 2^63) sets bit 63 of -a.
inline bool AnyOutOfRange(const double* v, long n) {
  constexpr std::uint64_t kAbs = 0x7fffffffffffffffULL;
  constexpr std::uint64_t kLo = 1023 - 100, kHi = 1023 + 100;
  std::uint64_t out = 0;
  for (long k = 0; k < n; ++k) {
    std::uint64_t b;
    std::memcpy(&b, v + k, sizeof b);
    const std::uint64_t a = b & kAbs;
    const std::uint64_t e = a >> 52;
    const std::uint64_t nonzero = (std::uint64_t{0} - a) >> 63;
    const std::uint64_t outside = ((e + (2047 - kHi)) >> 11) | ((e - kLo) >> 63);
    out |= nonzero & outside;
  }
  return out != 0;
}

template <int N>
inline double Dot(const double* a, const double* b) {
  double s = 0.0;
  for (int i = 0; i < N; ++i) s += a[i] * b[i];
  return s;
}

// Rows whose largest entry lies in [2^-kRowExp, 2^kRowExp] are used as given;
// others are scaled by a power of two into [1, 2) (exact: the scaled row
// gives the same bits as a row of that size), so |g|^2, |z|^2 and the
// violation test never overflow or underflow.
constexpr int kRowExp = 100;

// Objectives with |q|_inf >= 2^kObjExp are scaled (see SolveImpl).
constexpr int kObjExp = 512;

// Exponent e with max_i |2^e g_i| in [1, 2), or 0 when max_i |g_i| is in
// [2^-kRowExp, 2^(kRowExp+1)) or the row is zero. The common case reads the
// exponent bits only. e ranges over [-1023, 1074]: 2^e itself may not be a
// double (a subnormal row needs 2^1074), so rows are scaled entry by entry
// with std::ldexp (ScaleExp), which is exact whenever the result is normal.
template <int N>
inline int RowExp(const double* g) {
  double mx = 0.0;
  for (int i = 0; i < N; ++i) mx = std::fmax(mx, std::fabs(g[i]));
  std::uint64_t b;
  std::memcpy(&b, &mx, sizeof b);
  const int biased = static_cast<int>(b >> 52);  // sign bit is 0
  if (mx == 0.0 || (biased >= 1023 - kRowExp && biased <= 1023 + kRowExp)) return 0;
  int e = 0;
  std::frexp(mx, &e);  // mx = f 2^e, f in [0.5, 1)
  return 1 - e;
}

// v 2^e: exact for a normal result; overflows to inf and underflows to a
// subnormal or 0 as the product would.
inline double ScaleExp(double v, int e) { return e == 0 ? v : std::ldexp(v, e); }

// h 2^e for a row scaled by 2^e (e = RowExp, plus the objective's exponent):
// +inf (a row every point in range meets) becomes the largest double; -inf
// (one no point in range meets) stays, and the solve answers kInvalidInput; a
// non-zero h that underflows keeps its sign as the smallest subnormal (for a
// zero row the sign of h is what decides feasibility).
inline double ScaledRhs(double hk, int e) {
  const double r = ScaleExp(hk, e);
  if (r == 0.0 && hk != 0.0) return std::copysign(std::numeric_limits<double>::denorm_min(), hk);
  return r == std::numeric_limits<double>::infinity() ? std::numeric_limits<double>::max() : r;
}

// Thin QR of the active normals: N = Q R with orthonormal columns Q[c] and
// upper-triangular R (R[r][c], r <= c).
template <int N>
struct ActiveFactor {
  double Q[N][N];
  double R[N][N];

  // w = Q^T g and z = g - Q w over the first na columns, twice (for
  // orthogonality to working accuracy).
  void Split(int na, const double* g, double* w, double* z) const {
    for (int i = 0; i < N; ++i) z[i] = g[i];
    for (int c = 0; c < na; ++c) w[c] = 0.0;
    for (int pass = 0; pass < 2; ++pass) {
      for (int c = 0; c < na; ++c) {
        const double s = Dot<N>(Q[c], z);
        w[c] += s;
        for (int i = 0; i < N; ++i) z[i] -= s * Q[c][i];
      }
    }
  }

  // Appends column g given w = Q^T g and z = g - Q w (Split).
  void Append(int na, const double* w, const double* z, double znorm) {
    if (na >= N) return;  // Unreachable: a full active set makes every row dependent.
    for (int r = 0; r < na; ++r) R[r][na] = w[r];
    R[na][na] = znorm;
    const double inv = 1.0 / znorm;
    for (int i = 0; i < N; ++i) Q[na][i] = z[i] * inv;
  }

  // x = q - Q (Q^T q - R^{-T} h_A): the projection of q onto the affine set
  // {N^T x = h_A} of the active rows (ha: their right-hand sides).
  void Project(int na, const double* ha, const double* q, double* x) const {
    double y[N];
    for (int c = 0; c < na; ++c) {
      double s = ha[c];
      for (int j = 0; j < c; ++j) s -= R[j][c] * y[j];
      y[c] = s / R[c][c];
    }
    for (int i = 0; i < N; ++i) x[i] = q[i];
    for (int c = 0; c < na; ++c) {
      const double e = Dot<N>(Q[c], q) - y[c];
      for (int i = 0; i < N; ++i) x[i] -= e * Q[c][i];
    }
  }

  // Multipliers lam of the active rows at that projection: x = q - N lam with
  // N^T N lam = N^T q - h_A, i.e. R lam = Q^T q - R^{-T} h_A. False when one
  // is negative or not finite.
  bool Multipliers(int na, const double* ha, const double* q, double* lam) const {
    if (na > N) return false;
    double e[N];
    for (int c = 0; c < na; ++c) {
      double s = ha[c];
      for (int j = 0; j < c; ++j) s -= R[j][c] * e[j];
      e[c] = s / R[c][c];
    }
    for (int c = 0; c < na; ++c) e[c] = Dot<N>(Q[c], q) - e[c];
    for (int c = na - 1; c >= 0; --c) {
      double s = e[c];
      for (int j = c + 1; j < na; ++j) s -= R[c][j] * lam[j];
      lam[c] = s / R[c][c];
      if (!(lam[c] >= 0.0 && lam[c] < std::numeric_limits<double>::infinity())) return false;
    }
    return true;
  }

  // Rebuilds the factor of the rows ga[0..na) by modified Gram-Schmidt with
  // one re-orthogonalisation pass.
  void Rebuild(int na, const double (*ga)[N]) {
    for (int c = 0; c < na && c < N; ++c) {
      double v[N];
      const double* g = ga[c];
      for (int i = 0; i < N; ++i) v[i] = g[i];
      for (int j = 0; j < c; ++j) {
        const double s = Dot<N>(Q[j], v);
        R[j][c] = s;
        for (int i = 0; i < N; ++i) v[i] -= s * Q[j][i];
      }
      for (int j = 0; j < c; ++j) {
        const double s = Dot<N>(Q[j], v);
        R[j][c] += s;
        for (int i = 0; i < N; ++i) v[i] -= s * Q[j][i];
      }
      const double nv = std::sqrt(Dot<N>(v, v));
      R[c][c] = nv;
      const double inv = 1.0 / nv;
      for (int i = 0; i < N; ++i) Q[c][i] = v[i] * inv;
    }
  }
};

template <int N>
// adopted_out: null (no adoption tried), or set to whether the warm set was adopted.
void SolveImpl(int m, const double* G, const double* h, const double* q_in, const ActiveSet* warm,
               QpResult* res, int max_iterations, bool* adopted_out) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  res->iterations = 0;
  res->active.size = 0;
  res->conflict.size = 0;

  // Rows with every non-zero entry in [2^-100, 2^101) (then all finite) are
  // used as given; otherwise each row is judged scaled (see `careful` below).
  const bool careful = AnyOutOfRange(G, static_cast<long>(m) * N);
  if (!AllFinite(q_in, N) || !AllFinite(h, m) ||
      (careful && !AllFinite(G, static_cast<long>(m) * N))) {
    res->status = QpStatus::kInvalidInput;
    return;
  }
  // Objective scale: with |q|_inf >= 2^kObjExp the problem is solved for
  // (q, h) 2^eo, eo < 0 putting |q|_inf into [2^(kObjExp-1), 2^kObjExp), and
  // x and the multipliers are scaled back by 2^-eo. Powers of two keep the
  // scaling exact (an h_k that underflows is below every tolerance of the
  // scaled problem), and residuals g^T x of rows in [2^-100, 2^101) then stay
  // far from overflow. Smaller q are used as given (eo = 0).
  int eo = 0;
  double q[N];
  {
    double qmax = 0.0;
    for (int i = 0; i < N; ++i) qmax = std::fmax(qmax, std::fabs(q_in[i]));
    int e = 0;
    std::frexp(qmax, &e);  // qmax = f 2^e, f in [0.5, 1)
    if (e > kObjExp) eo = kObjExp - e;
    for (int i = 0; i < N; ++i) q[i] = ScaleExp(q_in[i], eo);
  }
  // h_k of the scaled problem (h is finite: with eo = 0, h_k itself).
  auto rhs = [&](int k) { return eo == 0 ? h[k] : ScaledRhs(h[k], eo); };

  double xscale = 1.0;
  for (int i = 0; i < N; ++i) {
    const double a = std::fabs(q[i]);
    xscale = a > xscale ? a : xscale;
  }
  // Row k is violated when g_k^T x - h_k > kFeasibilityTol (|g_k| xs + |h_k|),
  // xs = max(1, |q|_inf, |x|_inf): the rounding error of the residual grows
  // with |g_k|, |x| and |h_k|, and a test blind to them reads it as a
  // violation of rows through x (a feasible QP then looks infeasible, or a
  // duplicate of an active row is swapped in and out forever).
  // Rows of any size are exact only when each is judged scaled (RowExp):
  // `careful` above.
  double xs = xscale;
  double x[N];
  for (int i = 0; i < N; ++i) x[i] = q[i];
  // v - tol |h_k| > tol xs |g_k| for a row g in range (RowExp 0) with
  // residual v and right-hand side hk, compared in squares (no sqrt) while
  // the squares neither overflow nor underflow.
  auto violated_scaled = [&](const double* g, double v, double hk) {
    const double a = v - kFeasibilityTol * std::fabs(hk);
    if (a <= 0.0) return false;
    const double b = kFeasibilityTol * xs;
    const double gg = Dot<N>(g, g);
    if (a < kInf) {
      const double lhs = a * a;
      const double rr = b * b * gg;
      if (lhs < 1e300 && rr < 1e300 && lhs > 1e-300) return lhs > rr;
      return a > b * std::sqrt(gg);
    }
    // The residual overflowed (|x| near the double range): inf, or NaN when
    // products of both signs overflowed. The same test in units of xs.
    const double ix = 1.0 / xs;
    double xu[N];
    for (int i = 0; i < N; ++i) xu[i] = x[i] * ix;
    const double au = Dot<N>(g, xu) - hk * ix - kFeasibilityTol * std::fabs(hk) * ix;
    return au > kFeasibilityTol * std::sqrt(gg);
  };
  // The same for row k of G: v = g^T x - rhs(k) as computed, recomputed from
  // the scaled row when the row is out of range (v may then be inf or NaN).
  auto violated = [&](const double* g, double v, int k) {
    if (!careful) return violated_scaled(g, v, rhs(k));  // every row in range: RowExp is 0
    const int ec = RowExp<N>(g);
    if (ec == 0) return violated_scaled(g, v, rhs(k));
    double gs[N];
    for (int i = 0; i < N; ++i) gs[i] = ScaleExp(g[i], ec);
    const double hs = ScaledRhs(h[k], ec + eo);
    if (hs == -kInf) return true;  // no point in range meets it: taken, then rejected
    return violated_scaled(gs, Dot<N>(gs, x) - hs, hs);
  };
  constexpr double kDep2 = kDependenceTol * kDependenceTol;

  int act[N] = {};
  double lam[N] = {};    // multipliers of the scaled active rows
  int ea[N] = {};        // RowExp of each active row
  double ga[N][N] = {};  // the scaled active rows
  double ha[N] = {};     // their scaled right-hand sides
  int na = 0;
  ActiveFactor<N> f{};  // zeroed: only the first na rows are read, which the compiler cannot see
  int warm_pos = 0;
  int it = 0;
  const int max_it = max_iterations > 0 ? max_iterations : 4 * (m + N) + 8;

  // Rows found satisfied at the current x although the scan reads them as
  // violated (see the dependent case below); cleared whenever x moves.
  constexpr int kMaxExempt = 16;
  int exempt[kMaxExempt];
  int n_exempt = 0;

  // True when row k is active or exempt.
  auto is_active = [&](int k) {
    for (int c = 0; c < na; ++c) {
      if (act[c] == k) return true;
    }
    for (int e = 0; e < n_exempt; ++e) {
      if (exempt[e] == k) return true;
    }
    return false;
  };
  auto finish = [&](QpStatus status) {
    if (status == QpStatus::kOptimal && !AllFinite(x, N)) {
      // The minimiser is beyond the floating-point range.
      status = QpStatus::kInvalidInput;
    }
    for (int i = 0; i < N; ++i) res->x[i] = ScaleExp(x[i], -eo);
    if (status == QpStatus::kOptimal && !AllFinite(res->x.data(), N)) {
      status = QpStatus::kInvalidInput;  // x 2^-eo is beyond the double range
    }
    res->status = status;
    res->active.size = na;
    for (int c = 0; c < na; ++c) {
      res->active.index[c] = act[c];
      // The multiplier of the unscaled row and objective (+inf when beyond
      // the double range).
      res->multiplier[c] = ScaleExp(lam[c], ea[c] - eo);
    }
    res->iterations = it;
  };

  // Warm start by adoption: the previous active rows, when independent and
  // with non-negative multipliers at the projection of q onto their
  // intersection, are taken active at once. That point and those multipliers
  // are a state of the method as it would be after adding the rows one by one
  // (x the minimiser on the active rows' intersection, every multiplier >= 0),
  // so the iteration continues from it to the same optimum; on a sequence of
  // nearby problems it usually is the optimum, one scan of the rows away.
  // Rows added one by one in the same order give the same factor and the same
  // x bit for bit. Otherwise (a dependent or repeated row, a negative
  // multiplier, rows or objective out of the unscaled range) the solve starts
  // from q offering the warm rows first, as below. The method takes a row
  // only when it is violated; adopted rows are taken as they are, and a
  // nearly antiparallel pair it would not have taken fixes x less accurately.
  // So only an optimum reached from an adopted set is returned; any other
  // outcome is decided again without adoption (SolveQp), and infeasibility
  // certificates and failures are those of the method as it was.
  if (adopted_out != nullptr && warm != nullptr && warm->size > 0 && !careful && eo == 0) {
    const int warm_size = warm->size;
    bool adopted = warm_size <= N;
    for (int c = 0; c < warm_size && adopted; ++c) {
      const int k = warm->index[c];
      if (k < 0 || k >= m || is_active(k)) {
        adopted = false;
        break;
      }
      const double* gk = G + static_cast<long>(k) * N;
      double w[N];
      double z[N];
      f.Split(na, gk, w, z);
      const double zz = Dot<N>(z, z);
      if (!(zz > kDep2 * Dot<N>(gk, gk))) {
        adopted = false;
        break;
      }
      f.Append(na, w, z, std::sqrt(zz));
      act[na] = k;
      ea[na] = 0;
      for (int i = 0; i < N; ++i) ga[na][i] = gk[i];
      ha[na] = rhs(k);
      ++na;
    }
    if (adopted) adopted = f.Multipliers(na, ha, q, lam);
    if (adopted) {
      f.Project(na, ha, q, x);
      adopted = AllFinite(x, N);
    }
    *adopted_out = adopted;
    if (adopted) {
      warm_pos = warm->size;
      it = na;  // one iteration per row taken, as when they are added one by one
    } else {
      na = 0;
      for (int i = 0; i < N; ++i) x[i] = q[i];
    }
  }

  for (;;) {
    // Pick a violated row: previous active rows first, else the most violated.
    int p = -1;
    double viol = 0.0;
    xs = xscale;
    for (int i = 0; i < N; ++i) {
      const double a = std::fabs(x[i]);
      xs = a > xs ? a : xs;
    }
    if (warm != nullptr) {
      const int warm_size = warm->size < kMaxQpVars ? warm->size : kMaxQpVars;
      while (warm_pos < warm_size) {
        const int k = warm->index[warm_pos++];
        if (k < 0 || k >= m || is_active(k)) continue;
        const double* gk = G + static_cast<long>(k) * N;
        const double hk = rhs(k);
        const double v = Dot<N>(gk, x) - hk;
        if (violated(gk, v, k)) {
          p = k;
          viol = v;
          break;
        }
      }
    }
    if (p < 0) {
      const double* g = G;
      for (int k = 0; k < m; ++k, g += N) {
        const double hk = rhs(k);
        double v = Dot<N>(g, x) - hk;
        if (careful) {
          // The residual of a tiny row may underflow to 0: judge it scaled.
          const int ec = RowExp<N>(g);
          if (ec != 0) {
            double gs[N];
            for (int i = 0; i < N; ++i) gs[i] = ScaleExp(g[i], ec);
            v = Dot<N>(gs, x) - ScaledRhs(h[k], ec + eo);
          }
        }
        // !(v <= viol) also lets a NaN residual (an out-of-range row) through.
        if (!(v <= viol) && !is_active(k) && violated(g, v, k)) {
          p = k;
          viol = v == v ? v : kInf;
        }
      }
    }
    if (p < 0) {
      finish(QpStatus::kOptimal);
      return;
    }

    // Row p scaled into range: g = 2^ep g_p, hp = 2^ep h_p, viol = g^T x - hp.
    const double* gp = G + static_cast<long>(p) * N;
    const int ep = RowExp<N>(gp);
    double g[N];
    for (int i = 0; i < N; ++i) g[i] = ScaleExp(gp[i], ep);
    const double hp = ScaledRhs(h[p], ep + eo);
    if (hp == -kInf) {
      // g^T x <= -inf: no point of the double range meets row p.
      finish(QpStatus::kInvalidInput);
      return;
    }
    if (ep != 0 || !(viol < kInf)) viol = Dot<N>(g, x) - hp;
    const double gg = Dot<N>(g, g);
    double lam_p = 0.0;
    for (;;) {
      if (++it > max_it) {
        finish(QpStatus::kMaxIterations);
        return;
      }
      // At most N rows are ever active (they are independent); the clamp,
      // a no-op, lets the compiler see the bound of the loops below.
      na = na < N ? na : N;
      double w[N];
      double z[N];
      f.Split(na, g, w, z);
      const double zz = Dot<N>(z, z);
      const bool dependent = na == N || zz <= kDep2 * gg;
      // r = R^{-1} w: change of the active multipliers per unit of lam_p.
      double r[N] = {};
      for (int c = na - 1; c >= 0; --c) {
        double s = w[c];
        for (int j = c + 1; j < na; ++j) s -= f.R[c][j] * r[j];
        r[c] = s / f.R[c][c];
      }
      double t1 = kInf;
      int l = -1;
      for (int c = 0; c < na; ++c) {
        if (dependent && r[c] > 0.0) {
          // g_p = sum_c r_c g_c: a term with |r_c g_c| <= kDependenceTol |g_p|
          // is below the dependence tolerance (or rounding); taking it for a
          // positive coefficient would start a dual step of size lam_c / r_c
          // on noise.
          if (r[c] * r[c] * Dot<N>(ga[c], ga[c]) <= kDep2 * gg) r[c] = 0.0;
        }
        if (r[c] > 0.0) {
          const double tc = lam[c] / r[c];
          if (tc < t1) {
            t1 = tc;
            l = c;
          }
        }
      }
      // A violation beyond the double range (|g_p| |x| overflowed; viol inf or
      // NaN) is a full step of unbounded size: the row is added and x
      // recomputed by the projection (kInvalidInput if that overflows too).
      const double t2 = dependent ? kInf : (viol < kInf ? viol / zz : kInf);
      if (l < 0 && dependent) {
        // g_p = sum_c r_c g_c with every r_c <= 0: rows p and {c : r_c < 0}
        // have a non-negative combination 0 whose right-hand side
        // wh = h_p - sum_c r_c h_c is -viol in exact arithmetic.
        double wh = hp;
        double wscale = std::fabs(hp) + std::sqrt(gg) * xs;
        for (int c = 0; c < na; ++c) {
          wh -= r[c] * ha[c];
          wscale += std::fabs(r[c]) * (std::fabs(ha[c]) + std::sqrt(Dot<N>(ga[c], ga[c])) * xs);
        }
        // At x the active rows hold with equality, so viol = -wh + z^T x:
        // a violation beyond |z| xs (plus rounding) makes wh negative
        // whatever the size of x, and the certificate holds.
        bool certified = wh < -kFeasibilityTol * wscale ||
                         (wh < 0.0 && viol - std::sqrt(zz) * xs >
                                          kFeasibilityTol * (std::sqrt(gg) * xs + std::fabs(hp)));
        if (!certified && !(std::fabs(wh) + wscale + std::fabs(viol) < kInf)) {
          // |x| or h near the double range overflowed a term: the same tests
          // in units of xs.
          const double ix = 1.0 / xs;
          double xu[N];
          for (int i = 0; i < N; ++i) xu[i] = x[i] * ix;
          double whu = hp * ix;
          double wsu = std::fabs(hp) * ix + std::sqrt(gg);
          for (int c = 0; c < na; ++c) {
            whu -= r[c] * (ha[c] * ix);
            wsu += std::fabs(r[c]) * (std::fabs(ha[c]) * ix + std::sqrt(Dot<N>(ga[c], ga[c])));
          }
          const double violu = Dot<N>(g, xu) - hp * ix;
          certified = whu < -kFeasibilityTol * wsu ||
                      (whu < 0.0 && violu - std::sqrt(zz) >
                                        kFeasibilityTol * (std::sqrt(gg) + std::fabs(hp) * ix));
        }
        if (!certified) {
          // The certificate does not hold: the violation comes from the part
          // of g_p outside the span of the active rows (below kDependenceTol)
          // or from rounding. With g_p replaced by its projection onto that
          // span, row p is satisfied at x: exempt it until x moves, and give
          // its multiplier back to the rows it depends on.
          //
          // That holds when the active rows hold with equality at x: then
          // viol = -wh + z^T x <= |z| xs (wh >= 0 here). They hold only to
          // rounding, and that rounding reaches row p multiplied by r_c,
          // which nearly dependent active rows make large (they fix x only
          // to about eps xs over their angle). A violation beyond the bound
          // of a returned optimum, kDependenceTol |g_p| xs + kFeasibilityTol
          // (|g_p| xs + |h_p|), is such rounding: x moves by the least-norm
          // dx with g_c^T dx = delta_c = s tol_c sign(-r_c), tol_c the
          // feasibility tolerance of active row c and s = viol / sum_c |r_c|
          // tol_c, so that g_p^T dx = -viol and every active row stays within
          // half its tolerance. When that takes s > 1/2, or row p is still
          // beyond the bound after the move, x is no optimum within the
          // documented tolerance: kMaxIterations.
          const double bound = (kDependenceTol + kFeasibilityTol) * std::sqrt(gg) * xs +
                               kFeasibilityTol * std::fabs(hp);
          double v = Dot<N>(g, x) - hp;
          if (!(v <= bound)) {
            double tol[N];
            double den = 0.0;
            for (int c = 0; c < na; ++c) {
              tol[c] = kFeasibilityTol * (std::sqrt(Dot<N>(ga[c], ga[c])) * xs + std::fabs(ha[c]));
              den += std::fabs(r[c]) * tol[c];
            }
            const double s = v / den;
            if (!(s <= 0.5)) {
              finish(QpStatus::kMaxIterations);
              return;
            }
            double u[N];
            for (int c = 0; c < na; ++c) {
              double d = r[c] < 0.0 ? s * tol[c] : (r[c] > 0.0 ? -s * tol[c] : 0.0);
              for (int j = 0; j < c; ++j) d -= f.R[j][c] * u[j];
              u[c] = d / f.R[c][c];
            }
            for (int c = 0; c < na; ++c) {
              for (int i = 0; i < N; ++i) x[i] += u[c] * f.Q[c][i];
            }
            n_exempt = 0;
            v = Dot<N>(g, x) - hp;
            if (!(v <= bound)) {
              finish(QpStatus::kMaxIterations);
              return;
            }
          }
          if (n_exempt == kMaxExempt) {
            finish(QpStatus::kMaxIterations);
            return;
          }
          exempt[n_exempt++] = p;
          for (int c = 0; c < na; ++c) lam[c] = std::fmax(0.0, lam[c] + lam_p * r[c]);
          break;
        }
        // Weights of the unscaled rows: r_c 2^e_c (row p: 2^ep). With rows of
        // different scales (RowExp) they are shifted by one power of two
        // so the largest and smallest straddle 1 and stay representable.
        ConflictSet& cs = res->conflict;
        cs.size = 0;
        cs.index[cs.size] = p;
        cs.weight[cs.size++] = 1.0;
        bool scaled = ep != 0;
        for (int c = 0; c < na; ++c) {
          if (r[c] < 0.0) {
            cs.index[cs.size] = act[c];
            cs.weight[cs.size++] = -r[c];
            scaled = scaled || ea[c] != 0;
          }
        }
        if (scaled) {
          int e[kMaxQpVars + 1];
          int emax = std::numeric_limits<int>::min(), emin = std::numeric_limits<int>::max();
          for (int k = 0, c = 0; k < cs.size; ++k) {
            e[k] = ep;
            if (k > 0) {
              while (!(r[c] < 0.0)) ++c;
              e[k] = ea[c++];
            }
            const int mag = e[k] + std::ilogb(cs.weight[k]);
            emax = std::max(emax, mag);
            emin = std::min(emin, mag);
          }
          // Centred on 1, the largest below 2^1001; then the smallest raised
          // to a normal number, or at least kept above 0 (a weight that
          // underflows drops its row from the certificate), while the largest
          // stays finite.
          int shift = std::min(-(emax + emin) / 2, 1000 - emax);
          shift = std::min(std::max(shift, -1022 - emin), 1023 - emax);
          for (int k = 0; k < cs.size; ++k) cs.weight[k] = std::ldexp(cs.weight[k], e[k] + shift);
        }
        // The certificate as the caller reads it, on the rows as given, in
        // long double: sum_k w_k h_k below 1e-12 sum_k w_k |h_k| (ConflictSet).
        // With entries across the double range the scaled test above can
        // leave that sign to rounding (tests/fixtures/qp/fuzz_certificate_
        // tiny_h*): infeasibility is then not proven, and no optimum was found.
        long double sum_wh = 0.0L, sum_wabs = 0.0L;
        for (int k = 0; k < cs.size; ++k) {
          const long double w = cs.weight[k], hk = h[cs.index[k]];
          sum_wh += w * hk;
          sum_wabs += w * std::fabs(hk);
        }
        if (!(sum_wh < 1e-12L * sum_wabs)) {
          cs.size = 0;
          finish(QpStatus::kMaxIterations);
          return;
        }
        finish(QpStatus::kInfeasible);
        return;
      }
      const double t = t1 < t2 ? t1 : t2;
      if (!(t < kInf)) {
        // A step beyond the double range is taken only by a multiplier it
        // leaves unchanged (r_c = 0: the new row's own, lam_p = inf);
        // otherwise the dual values of this QP are beyond the double range.
        for (int c = 0; c < na; ++c) {
          if (r[c] != 0.0) {
            finish(QpStatus::kInvalidInput);
            return;
          }
        }
      }
      if (!dependent) {
        for (int i = 0; i < N; ++i) x[i] -= t * z[i];
        viol -= t * zz;
        n_exempt = 0;
      }
      // r_c = 0 leaves lam_c as it is (also for a step t beyond the double range).
      // t <= lam_c / r_c for r_c > 0, so lam_c stays >= 0 but for rounding
      // (t near lam_c / r_c, as in a tie t1 = t2), which would turn into a
      // negative multiplier of any size once scaled back by 2^(e_c - eo):
      // clamped at 0.
      for (int c = 0; c < na; ++c) {
        if (r[c] > 0.0) {
          lam[c] = std::fmax(0.0, lam[c] - t * r[c]);
        } else if (r[c] < 0.0) {
          lam[c] -= t * r[c];
        }
      }
      lam_p += t;
      if (t2 <= t1) {
        if (na >= N) break;  // Unreachable: t2 is finite only when na < N.
        f.Append(na, w, z, std::sqrt(zz));
        act[na] = p;
        lam[na] = lam_p;
        ea[na] = ep;
        for (int i = 0; i < N; ++i) ga[na][i] = g[i];
        ha[na] = hp;
        ++na;
        // x is now the projection of q onto {g_c^T x = h_c, c active};
        // recompute it from the factor instead of trusting x -= t z, whose
        // rounding error grows with t (a nearly dependent row gives
        // t ~ 1/|z|^2) and can make rows through x look violated, and a
        // feasible QP look infeasible.
        f.Project(na, ha, q, x);
        break;
      }
      // Partial step: row act[l] leaves the active set.
      for (int c = l; c + 1 < na; ++c) {
        act[c] = act[c + 1];
        lam[c] = lam[c + 1];
        ea[c] = ea[c + 1];
        for (int i = 0; i < N; ++i) ga[c][i] = ga[c + 1][i];
        ha[c] = ha[c + 1];
      }
      --na;
      f.Rebuild(na, ga);
    }
  }
}

}  // namespace

void SolveQp(int n, int m, const double* G, const double* h, const double* q, const ActiveSet* warm,
             QpResult* result, int max_iterations) {
  if (m < 0) {
    result->status = QpStatus::kInvalidInput;
    return;
  }
  auto solve = [&](bool* adopted) {
    switch (n) {
      case 1:
        SolveImpl<1>(m, G, h, q, warm, result, max_iterations, adopted);
        return;
      case 2:
        SolveImpl<2>(m, G, h, q, warm, result, max_iterations, adopted);
        return;
      case 3:
        SolveImpl<3>(m, G, h, q, warm, result, max_iterations, adopted);
        return;
      case 4:
        SolveImpl<4>(m, G, h, q, warm, result, max_iterations, adopted);
        return;
      default:
        result->status = QpStatus::kInvalidInput;
        return;
    }
  };
  bool adopted = false;
  solve(warm != nullptr ? &adopted : nullptr);
  // Only an optimum is taken from an adopted warm set (see SolveImpl); a solve
  // that did not adopt one is already the method's answer.
  if (adopted && result->status != QpStatus::kOptimal) solve(nullptr);
}

}  // namespace safeqp
