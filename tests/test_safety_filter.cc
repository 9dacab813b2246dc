// The properties of SPEC section 3 for the Conventional, RP and RPRF filters
// (core/safety_filter.h), one TEST_CASE per property.
//
// Every expected value is computed here from the formulas of SPEC section 3,
// not by calling the filters' own row builders:
//   a^o_j = c (1/|pt_ij| - 1/D_s)            (the paper's V = 1/|pt|, linear alpha_V)
//   RP rows        -phat_j^T v + (a^o_j / delta) d <= 0
//   RPRF rows      A^r_k v + a^r_k d <= 0, A^r_k = [cos(2 pi k/n_p), sin(2 pi k/n_p)],
//                  a^r_k = max_j K_kj a^s_j - sat(c_K (c_A - K_kj)) (K_kj a^s_j + c_P/delta)
//   P_w = {w : A^r w <= -a^r} is decided by an LP solved by vertex enumeration
//   (PwMargin below), independent of the QP solver.
// Random configurations come from fixed-seed std::mt19937_64 generators.
#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "alloc_counter.h"
#include "qp_oracle.h"
#include "safeqp/core/filter_map.h"
#include "safeqp/core/qp_solver.h"
#include "safeqp/core/safety_filter.h"

namespace {

using safeqp::FilterParams;
using safeqp::FilterResult;
using safeqp::FilterState;
using safeqp::FilterStatus;
using safeqp::FilterType;
using safeqp::FilterWorkspace;
using safeqp::SafetyFilter;

constexpr double kPi = 3.14159265358979323846;

// ---------------------------------------------------------------------------
// The paper's parameter sets (SPEC section 5), all with V = 1/|pt| and a
// linear alpha_V(s) = c s. vc_max bounds the commands drawn for them.

struct PaperSet {
  const char* name;
  double D, D_s, alpha_c, delta;
  int n_p;
  double c_K, c_P;
  double vc_max;
};

const PaperSet kExample3{"Example 3", 0.6, 0.68, 1.0, 100.0, 5, 1.0, 2.5, 1.5};
const PaperSet kSecVIB{"Sec. VI-B", 0.6, 0.65, 0.75, 100.0, 11, 1.0, 2.0 * std::sqrt(2.0), 3.0};
const PaperSet kSecVIC{"Sec. VI-C", 0.2, 0.3, 0.3, 100.0, 11, 1.0, 1.0, 3.0};
const PaperSet* const kPaperSets[] = {&kExample3, &kSecVIB, &kSecVIC};

FilterParams Params(const PaperSet& ps, FilterType type) {
  FilterParams p;
  p.name = ps.name;
  p.type = type;
  p.barrier.D = ps.D;
  p.barrier.D_s = ps.D_s;
  p.barrier.alpha_c = ps.alpha_c;
  p.delta = ps.delta;
  p.n_p = ps.n_p;
  p.c_K = ps.c_K;
  p.c_P = ps.c_P;
  return p;
}

std::unique_ptr<SafetyFilter> Make(const PaperSet& ps, FilterType type) {
  auto f = SafetyFilter::Create(Params(ps, type), 2);
  REQUIRE(f != nullptr);
  return f;
}

// ---------------------------------------------------------------------------
// Independent reference formulas.

struct Config {
  std::array<double, 2> p{};
  std::vector<double> nb;  // m x 2
  std::array<double, 2> vc{};
  int m() const { return static_cast<int>(nb.size() / 2); }
};

std::string Describe(const Config& c) {
  std::ostringstream os;
  os.precision(17);
  os << "p = [" << c.p[0] << ", " << c.p[1] << "], v_c = [" << c.vc[0] << ", " << c.vc[1]
     << "], neighbours:";
  for (int j = 0; j < c.m(); ++j) os << " [" << c.nb[2 * j] << ", " << c.nb[2 * j + 1] << "]";
  return os.str();
}

// phat_j and a^s_j = a^o_j / delta for every neighbour.
struct RefRows {
  std::vector<std::array<double, 2>> phat;
  std::vector<double> a_s;
};

RefRows ReferenceRows(const PaperSet& ps, const Config& c) {
  RefRows r;
  for (int j = 0; j < c.m(); ++j) {
    const double dx = c.p[0] - c.nb[2 * j], dy = c.p[1] - c.nb[2 * j + 1];
    const double dist = std::hypot(dx, dy);
    r.phat.push_back({dx / dist, dy / dist});
    r.a_s.push_back(ps.alpha_c * (1.0 / dist - 1.0 / ps.D_s) / ps.delta);
  }
  return r;
}

std::array<double, 2> PolygonRow(int n_p, int k) {  // k = 0..n_p-1 is row k+1
  const double t = 2.0 * kPi * (k + 1) / n_p;
  return {std::cos(t), std::sin(t)};
}

std::vector<double> ReferenceAr(const PaperSet& ps, const Config& c) {
  const RefRows rows = ReferenceRows(ps, c);
  const double c_A = std::cos(2.0 * kPi / ps.n_p);
  std::vector<double> a_r(ps.n_p, -std::numeric_limits<double>::infinity());
  for (int k = 0; k < ps.n_p; ++k) {
    const auto A = PolygonRow(ps.n_p, k);
    for (int j = 0; j < c.m(); ++j) {
      const double K = -(A[0] * rows.phat[j][0] + A[1] * rows.phat[j][1]);
      const double sat = std::min(1.0, std::max(0.0, ps.c_K * (c_A - K)));
      const double phi = K * rows.a_s[j] - sat * (K * rows.a_s[j] + ps.c_P / ps.delta);
      a_r[k] = std::max(a_r[k], phi);
    }
  }
  return a_r;
}

double MaxAbs(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s = std::max(s, std::fabs(x));
  return s;
}

// LP oracle: mu = min_w max_k (A^r_k w + a^r_k), so P_w is empty iff mu > 0
// and mu is the signed margin (rows are unit vectors: a distance). Solved by
// enumerating the vertices of {(w, t) : A^r_k w - t <= -a^r_k}: every triple of
// rows (three points of a circle are never collinear, so every triple is a
// vertex candidate), keeping the feasible one with the least t.
double PwMargin(int n_p, const std::vector<double>& a_r) {
  const double tol = 1e-13 * std::max(MaxAbs(a_r), 1e-300);
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i < n_p; ++i) {
    for (int j = i + 1; j < n_p; ++j) {
      for (int l = j + 1; l < n_p; ++l) {
        Eigen::Matrix3d M;
        Eigen::Vector3d b;
        const int idx[3] = {i, j, l};
        for (int r = 0; r < 3; ++r) {
          const auto A = PolygonRow(n_p, idx[r]);
          M.row(r) << A[0], A[1], -1.0;
          b[r] = -a_r[idx[r]];
        }
        const Eigen::Vector3d s = M.fullPivLu().solve(b);
        const double t = s[2];
        if (!(t < best)) continue;
        bool feasible = true;
        for (int k = 0; k < n_p && feasible; ++k) {
          const auto A = PolygonRow(n_p, k);
          feasible = A[0] * s[0] + A[1] * s[1] + a_r[k] <= t + tol;
        }
        if (feasible) best = t;
      }
    }
  }
  return best;
}

// Relative margin of P_w at configuration c: mu / max_k |a^r_k|.
double RelativeMargin(const PaperSet& ps, const Config& c) {
  const std::vector<double> a_r = ReferenceAr(ps, c);
  return PwMargin(ps.n_p, a_r) / MaxAbs(a_r);
}

// Worst RP-row value -phat_j^T v + a^s_j d over j.
double WorstRpRow(const PaperSet& ps, const Config& c, const FilterResult& r) {
  const RefRows rows = ReferenceRows(ps, c);
  double worst = -std::numeric_limits<double>::infinity();
  for (int j = 0; j < c.m(); ++j) {
    const double g = -(rows.phat[j][0] * r.v_star[0] + rows.phat[j][1] * r.v_star[1]);
    worst = std::max(worst, g + rows.a_s[j] * r.d);
  }
  return worst;
}

// Worst RPRF-row value A^r_k v + a^r_k d over k.
double WorstRprfRow(const PaperSet& ps, const Config& c, const FilterResult& r) {
  const std::vector<double> a_r = ReferenceAr(ps, c);
  double worst = -std::numeric_limits<double>::infinity();
  for (int k = 0; k < ps.n_p; ++k) {
    const auto A = PolygonRow(ps.n_p, k);
    worst = std::max(worst, A[0] * r.v_star[0] + A[1] * r.v_star[1] + a_r[k] * r.d);
  }
  return worst;
}

// ---------------------------------------------------------------------------
// Random configurations: agent in [-2, 2]^2, 1-6 neighbours at distances in
// (D, D + 4 (D_s - D)] (where the barrier is active) or, one in three, in
// (D, 3 m], command uniform in the disc of radius vc_max.

class ConfigGenerator {
 public:
  explicit ConfigGenerator(std::uint64_t seed) : rng_(seed) {}
  double U(double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng_); }
  int I(int a, int b) { return std::uniform_int_distribution<int>(a, b)(rng_); }

  Config Make(const PaperSet& ps) {
    Config c;
    c.p = {U(-2.0, 2.0), U(-2.0, 2.0)};
    const int m = I(1, 6);
    for (int j = 0; j < m; ++j) {
      const double r = I(0, 2) == 0 ? U(ps.D, 3.0) : U(ps.D, ps.D + 4.0 * (ps.D_s - ps.D));
      const double a = U(0.0, 2.0 * kPi);
      c.nb.push_back(c.p[0] + std::max(r, ps.D * (1.0 + 1e-9)) * std::cos(a));
      c.nb.push_back(c.p[1] + std::max(r, ps.D * (1.0 + 1e-9)) * std::sin(a));
    }
    const double s = ps.vc_max * std::sqrt(U(0.0, 1.0));
    const double a = U(0.0, 2.0 * kPi);
    c.vc = {s * std::cos(a), s * std::sin(a)};
    return c;
  }

  std::mt19937_64& rng() { return rng_; }

 private:
  std::mt19937_64 rng_;
};

FilterResult Evaluate(const SafetyFilter& f, const Config& c, FilterState* state) {
  FilterWorkspace ws(std::max(c.m(), 1), static_cast<int>(f.basis().rows.rows()));
  FilterResult r;
  f.Evaluate(c.p.data(), c.nb.data(), c.m(), c.vc.data(), state, &ws, &r);
  return r;
}

FilterResult EvaluateFresh(const SafetyFilter& f, const Config& c) {
  FilterState state;
  return Evaluate(f, c, &state);
}

Config WithPosition(Config c, double x, double y) {
  c.p = {x, y};
  return c;
}

/// Two positions on either side of margin = 0 by a hair (the numerical trap of
/// SPEC section 3). A random configuration a with margin > 1e-10 and at least
/// `min_m` neighbours, a random position b within D/2 of it, outside every
/// neighbour's D disk, with margin < -1e-10; on the segment a-b, bisection
/// for a margin in [lo, hi] (`empty`) and in [-hi, -lo] (`nonempty`). False
/// when this draw gives no such pair.
struct Straddle {
  Config empty, nonempty;
  double m_empty = 0.0, m_nonempty = 0.0;
};

bool DrawStraddle(ConfigGenerator* gen, const PaperSet& ps,
                  double (*margin)(const PaperSet&, const Config&), int min_m, double lo, double hi,
                  Straddle* out) {
  const Config a = gen->Make(ps);
  if (a.m() < min_m || !(margin(ps, a) > 1e-10)) return false;
  const double r = gen->U(0.0, 0.5 * ps.D), th = gen->U(0, 2 * kPi);
  const Config b = WithPosition(a, a.p[0] + r * std::cos(th), a.p[1] + r * std::sin(th));
  bool outside = true;
  for (int j = 0; j < b.m(); ++j) {
    outside = outside && std::hypot(b.p[0] - b.nb[2 * j], b.p[1] - b.nb[2 * j + 1]) > ps.D;
  }
  if (!outside || !(margin(ps, b) < -1e-10)) return false;
  auto at = [&](double t) {
    return WithPosition(a, a.p[0] + t * (b.p[0] - a.p[0]), a.p[1] + t * (b.p[1] - a.p[1]));
  };
  // Bisect on t in [0, 1] for a margin in [w_lo, w_hi]; the margin is above
  // the window at 0 and below it at 1.
  auto find = [&](double w_lo, double w_hi, double* m) {
    double t_lo = 0.0, t_hi = 1.0;
    for (int it = 0; it < 200; ++it) {
      const double t = 0.5 * (t_lo + t_hi);
      *m = margin(ps, at(t));
      if (*m > w_hi) {
        t_lo = t;
      } else if (*m < w_lo) {
        t_hi = t;
      } else {
        return t;
      }
    }
    return -1.0;
  };
  const double t_a = find(lo, hi, &out->m_empty);
  const double t_b = find(-hi, -lo, &out->m_nonempty);
  if (t_a < 0.0 || t_b < 0.0) return false;
  out->empty = at(t_a);
  out->nonempty = at(t_b);
  return true;
}

}  // namespace

// ---------------------------------------------------------------------------

TEST_CASE("Rprf solution satisfies the RP constraints (P^r is a subset of P^s)", "[filter]") {
  for (const PaperSet* ps : kPaperSets) {
    SECTION(ps->name) {
      auto rprf = Make(*ps, FilterType::kRprf);
      ConfigGenerator gen(11);
      long ok = 0, braking = 0;
      for (int i = 0; i < 20000; ++i) {
        const Config c = gen.Make(*ps);
        const FilterResult r = EvaluateFresh(*rprf, c);
        INFO(Describe(c) << "\nstatus " << ToString(r.status) << ", d = " << r.d);
        REQUIRE((r.status == FilterStatus::kOk || r.status == FilterStatus::kBraking));
        (r.status == FilterStatus::kOk ? ok : braking)++;
        REQUIRE(r.d >= 0.0);
        REQUIRE(r.d <= ps->delta);  // Exactly: the reported d is clamped to the bounds
        // The filter's own (reshaped) rows, rebuilt here, hold to QP accuracy ...
        REQUIRE(WorstRprfRow(*ps, c, r) <= 1e-9);
        // ... and so do the RP rows: the proposition.
        REQUIRE(WorstRpRow(*ps, c, r) <= 1e-9);
      }
      INFO(ok << " ok, " << braking << " braking");
      CHECK(ok > 10000);
      CHECK(braking > 0);
    }
  }
}

TEST_CASE("Rprf d_i = 0 implies v* = 0", "[filter]") {
  // At the QP level (rows built here, solved by SolveQp) and at the filter
  // level: wherever P_w is empty with a clear margin the QP's own solution
  // has d = 0 and v = 0 (the polytope {A^r v <= 0} is {0}), and the filter
  // reports braking with exactly v* = 0, d = 0.
  for (const PaperSet* ps : kPaperSets) {
    SECTION(ps->name) {
      auto rprf = Make(*ps, FilterType::kRprf);
      ConfigGenerator gen(22);
      long empty = 0;
      for (int i = 0; i < 20000; ++i) {
        const Config c = gen.Make(*ps);
        const FilterResult r = EvaluateFresh(*rprf, c);
        INFO(Describe(c));
        if (r.d == 0.0 || r.status == FilterStatus::kBraking) {
          REQUIRE(r.status == FilterStatus::kBraking);
          REQUIRE(r.d == 0.0);
          REQUIRE(r.v_star[0] == 0.0);
          REQUIRE(r.v_star[1] == 0.0);
        }
        const std::vector<double> a_r = ReferenceAr(*ps, c);
        if (PwMargin(ps->n_p, a_r) <= 1e-6 * MaxAbs(a_r)) continue;
        ++empty;
        // Rows [A^r_k, a^r_k] <= 0, -d <= 0, d <= delta.
        std::vector<double> G, h;
        for (int k = 0; k < ps->n_p; ++k) {
          const auto A = PolygonRow(ps->n_p, k);
          G.insert(G.end(), {A[0], A[1], a_r[k]});
          h.push_back(0.0);
        }
        G.insert(G.end(), {0.0, 0.0, -1.0, 0.0, 0.0, 1.0});
        h.insert(h.end(), {0.0, ps->delta});
        const double q[3] = {c.vc[0], c.vc[1], ps->delta};
        safeqp::QpResult qp;
        safeqp::SolveQp(3, ps->n_p + 2, G.data(), h.data(), q, nullptr, &qp);
        REQUIRE(qp.status == safeqp::QpStatus::kOptimal);
        CHECK(std::fabs(qp.x[2]) <= 1e-9 * ps->delta);
        CHECK(std::hypot(qp.x[0], qp.x[1]) <= 1e-9 * ps->vc_max);
        REQUIRE(r.status == FilterStatus::kBraking);
      }
      INFO(empty << " configurations with an empty P_w");
      CHECK(empty > 20);
    }
  }
}

TEST_CASE("Rprf d_i > 0 implies d_i >= delta/2 for the paper's parameter sets", "[filter]") {
  // Also: wherever P_w is non-empty with a clear margin the filter does not brake.
  for (const PaperSet* ps : kPaperSets) {
    SECTION(ps->name) {
      auto rprf = Make(*ps, FilterType::kRprf);
      ConfigGenerator gen(33);
      long positive = 0;
      double d_min = std::numeric_limits<double>::infinity();
      for (int i = 0; i < 20000; ++i) {
        const Config c = gen.Make(*ps);
        const FilterResult r = EvaluateFresh(*rprf, c);
        INFO(Describe(c) << "\nd = " << r.d);
        if (RelativeMargin(*ps, c) < -1e-6) REQUIRE(r.status == FilterStatus::kOk);
        if (r.d > 0.0) {
          ++positive;
          d_min = std::min(d_min, r.d);
          REQUIRE(r.d >= ps->delta / 2.0);
        }
      }
      INFO(positive << " with d > 0, smallest d = " << d_min);
      CHECK(positive > 10000);
    }
  }
}

TEST_CASE("Far from everything with a compatible command every filter passes v^c through",
          "[filter]") {
  for (const PaperSet* ps : kPaperSets) {
    SECTION(ps->name) {
      auto conv = Make(*ps, FilterType::kConventional);
      auto rp = Make(*ps, FilterType::kRp);
      auto rprf = Make(*ps, FilterType::kRprf);
      ConfigGenerator gen(44);
      long compatible = 0;
      for (int i = 0; i < 5000; ++i) {
        Config c;
        c.p = {gen.U(-2, 2), gen.U(-2, 2)};
        for (int j = gen.I(0, 6); j > 0; --j) {
          const double r = gen.U(5.0, 50.0), a = gen.U(0, 2 * kPi);
          c.nb.insert(c.nb.end(), {c.p[0] + r * std::cos(a), c.p[1] + r * std::sin(a)});
        }
        const double s = gen.U(0.0, 1.0), a = gen.U(0, 2 * kPi);
        c.vc = {s * std::cos(a), s * std::sin(a)};
        // Compatible: v^c satisfies the conventional rows, and (v^c, delta)
        // the RP and RPRF rows; computed with the reference formulas.
        const RefRows rows = ReferenceRows(*ps, c);
        bool conv_ok = true, rp_ok = true;
        for (int j = 0; j < c.m(); ++j) {
          const double g = -(rows.phat[j][0] * c.vc[0] + rows.phat[j][1] * c.vc[1]);
          conv_ok = conv_ok && g + rows.a_s[j] * ps->delta <= 0.0;
          rp_ok = rp_ok && g + rows.a_s[j] * ps->delta <= 0.0;
        }
        bool rprf_ok = true;
        if (c.m() > 0) {
          const std::vector<double> a_r = ReferenceAr(*ps, c);
          for (int k = 0; k < ps->n_p; ++k) {
            const auto A = PolygonRow(ps->n_p, k);
            rprf_ok = rprf_ok && A[0] * c.vc[0] + A[1] * c.vc[1] + a_r[k] * ps->delta <= 0.0;
          }
        }
        if (!(conv_ok && rp_ok && rprf_ok)) continue;
        ++compatible;
        INFO(Describe(c));
        const FilterResult rc = EvaluateFresh(*conv, c);
        REQUIRE(rc.status == FilterStatus::kOk);
        CHECK(rc.v_star[0] == c.vc[0]);
        CHECK(rc.v_star[1] == c.vc[1]);
        for (const SafetyFilter* f : {rp.get(), rprf.get()}) {
          const FilterResult r = EvaluateFresh(*f, c);
          REQUIRE(r.status == FilterStatus::kOk);
          CHECK(r.v_star[0] == c.vc[0]);
          CHECK(r.v_star[1] == c.vc[1]);
          CHECK(r.d == ps->delta);
        }
      }
      INFO(compatible << " compatible configurations");
      CHECK(compatible > 1000);
    }
  }
}

TEST_CASE("Rprf braking is latched until FilterState::Reset", "[filter]") {
  const PaperSet& ps = kSecVIB;
  auto rprf = Make(ps, FilterType::kRprf);
  // Squeezed between two obstacles 0.62 m away on either side (D < 0.62 < D_s):
  // opposite normals with positive offsets, P_w is empty.
  Config squeezed;
  squeezed.p = {0.0, 0.0};
  squeezed.nb = {0.62, 0.0, -0.62, 0.0};
  squeezed.vc = {2.0, -2.0};
  REQUIRE(RelativeMargin(ps, squeezed) > 1e-3);
  Config far = WithPosition(squeezed, 0.0, 50.0);
  far.vc = {0.1, 0.1};
  REQUIRE(RelativeMargin(ps, far) < -1e-3);

  FilterState state;
  FilterResult r = Evaluate(*rprf, squeezed, &state);
  REQUIRE(r.status == FilterStatus::kBraking);
  CHECK(state.braked);
  for (int call = 0; call < 3; ++call) {
    r = Evaluate(*rprf, far, &state);
    CHECK(r.status == FilterStatus::kBraking);
    CHECK(r.v_star[0] == 0.0);
    CHECK(r.v_star[1] == 0.0);
    CHECK(r.d == 0.0);
  }
  state.Reset();
  CHECK_FALSE(state.braked);
  CHECK(state.warm.size == 0);
  r = Evaluate(*rprf, far, &state);
  CHECK(r.status == FilterStatus::kOk);
  CHECK(r.v_star[0] == far.vc[0]);
  CHECK(r.v_star[1] == far.vc[1]);
  CHECK(r.d == ps.delta);

  // RP has no latch: the same sequence recovers at once.
  auto rp = Make(ps, FilterType::kRp);
  FilterState rp_state;
  r = Evaluate(*rp, squeezed, &rp_state);
  CHECK(r.d == Approx(0.0).margin(1e-9));
  r = Evaluate(*rp, far, &rp_state);
  CHECK(r.status == FilterStatus::kOk);
  CHECK(r.d == ps.delta);
  CHECK_FALSE(rp_state.braked);
}

TEST_CASE("Rprf decides braking exactly where P_w is empty by a hair", "[filter]") {
  // The numerical trap of SPEC section 3. On a segment from a braking to a
  // non-braking position (classified by the LP oracle, not by the filter),
  // bisect for the two positions whose relative margin mu / max|a^r| lies in
  // [2e-11, 1e-10] (P_w empty by a hair) and in [-1e-10, -2e-11] (non-empty
  // by a hair). On the empty side the filter must brake with d = 0 and
  // v* = 0 exactly; on the other side it must not, and d >= delta/2.
  for (const PaperSet* ps : kPaperSets) {
    SECTION(ps->name) {
      auto rprf = Make(*ps, FilterType::kRprf);
      ConfigGenerator gen(55);
      int segments = 0, attempts = 0;
      while (segments < 40 && attempts < 200000) {
        ++attempts;
        Straddle st;
        if (!DrawStraddle(&gen, *ps, RelativeMargin, 0, 2e-11, 1e-10, &st)) continue;
        ++segments;
        const Config &ca = st.empty, &cb = st.nonempty;
        const double m_a = st.m_empty, m_b = st.m_nonempty;
        const FilterResult ra = EvaluateFresh(*rprf, ca);
        const FilterResult rb = EvaluateFresh(*rprf, cb);
        INFO("empty side (margin " << m_a << "): " << Describe(ca) << "\n  status "
                                   << ToString(ra.status) << ", d = " << ra.d);
        INFO("non-empty side (margin " << m_b << "): " << Describe(cb) << "\n  status "
                                       << ToString(rb.status) << ", d = " << rb.d);
        CHECK(ra.status == FilterStatus::kBraking);
        CHECK(ra.d == 0.0);
        CHECK(ra.v_star[0] == 0.0);
        CHECK(ra.v_star[1] == 0.0);
        CHECK(rb.status == FilterStatus::kOk);
        CHECK(rb.d >= ps->delta / 2.0);
      }
      CHECK(segments == 40);
    }
  }
}

namespace {

// LP oracle for RP: mu = min_w max_j (-phat_j^T w + a^s_j), so P_w = {w :
// -phat_j^T w + a^s_j <= 0} is empty iff mu > 0. -inf when every phat_j lies
// in an open half-plane (then a direction w -> infinity satisfies every row),
// else the least t over the feasible vertices of {(w, t) : -phat_j^T w - t <=
// -a^s_j} (triples of rows).
double RpPwMargin(const RefRows& rows) {
  const int m = static_cast<int>(rows.a_s.size());
  std::vector<double> ang;
  for (const auto& ph : rows.phat) ang.push_back(std::atan2(ph[1], ph[0]));
  std::sort(ang.begin(), ang.end());
  double gap = ang.empty() ? 2 * kPi : ang.front() + 2 * kPi - ang.back();
  for (size_t k = 1; k < ang.size(); ++k) gap = std::max(gap, ang[k] - ang[k - 1]);
  if (gap > kPi) return -std::numeric_limits<double>::infinity();
  const double tol = 1e-13 * std::max(MaxAbs(rows.a_s), 1e-300);
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i < m; ++i) {
    for (int j = i + 1; j < m; ++j) {
      for (int l = j + 1; l < m; ++l) {
        Eigen::Matrix3d M;
        Eigen::Vector3d b;
        const int idx[3] = {i, j, l};
        for (int r = 0; r < 3; ++r) {
          M.row(r) << -rows.phat[idx[r]][0], -rows.phat[idx[r]][1], -1.0;
          b[r] = -rows.a_s[idx[r]];
        }
        Eigen::FullPivLU<Eigen::Matrix3d> lu(M);
        if (lu.rank() < 3) continue;
        const Eigen::Vector3d s = lu.solve(b);
        if (!(s[2] < best)) continue;
        bool feasible = true;
        for (int k = 0; k < m && feasible; ++k) {
          feasible = -rows.phat[k][0] * s[0] - rows.phat[k][1] * s[1] + rows.a_s[k] <= s[2] + tol;
        }
        if (feasible) best = s[2];
      }
    }
  }
  return best;
}

double RpRelativeMargin(const PaperSet& ps, const Config& c) {
  const RefRows rows = ReferenceRows(ps, c);
  return RpPwMargin(rows) / MaxAbs(rows.a_s);
}

}  // namespace

TEST_CASE("Rp decides the empty set exactly where P_w is empty by a hair", "[filter]") {
  // RP's rows are homogeneous in (v*, d_i): d_i = 0 is forced exactly when
  // P_w = {w : -phat_j^T w + a^s_j <= 0} is empty, which is also exactly
  // where the conventional QP is infeasible. On a segment from an empty to a
  // non-empty position (LP oracle above), bisect for relative margins in
  // [1e-10, 3e-10] and [-3e-10, -1e-10] (the solvers' tolerance is ~1e-12 of
  // |w| + 1, and P_w's points may lie far out: 4.5e-11 was seen to be within
  // it on one of 120 segments). Empty side: RP d = 0 exactly, v*
  // the projection of v^c onto the cone {phat_j^T v >= 0} (brute-force QP
  // oracle, 1e-9), conventional infeasible. Other side: RP d > 0 with its rows
  // met, conventional ok.
  for (const PaperSet* ps : kPaperSets) {
    SECTION(ps->name) {
      auto rp = Make(*ps, FilterType::kRp);
      auto conv = Make(*ps, FilterType::kConventional);
      ConfigGenerator gen(56);
      int segments = 0, attempts = 0;
      while (segments < 40 && attempts < 400000) {
        ++attempts;
        Straddle st;
        if (!DrawStraddle(&gen, *ps, RpRelativeMargin, 3, 1e-10, 3e-10, &st)) continue;
        ++segments;
        const Config &ca = st.empty, &cb = st.nonempty;
        const double m_a = st.m_empty, m_b = st.m_nonempty;
        const FilterResult ra = EvaluateFresh(*rp, ca);
        const FilterResult rb = EvaluateFresh(*rp, cb);
        const FilterResult ca_conv = EvaluateFresh(*conv, ca);
        const FilterResult cb_conv = EvaluateFresh(*conv, cb);
        INFO("empty side (margin " << m_a << "): " << Describe(ca) << "\n  rp "
                                   << ToString(ra.status) << ", d = " << ra.d << ", conventional "
                                   << ToString(ca_conv.status));
        INFO("non-empty side (margin " << m_b << "): " << Describe(cb) << "\n  rp "
                                       << ToString(rb.status) << ", d = " << rb.d
                                       << ", conventional " << ToString(cb_conv.status));
        CHECK(ra.status == FilterStatus::kOk);
        CHECK(ra.d == 0.0);
        CHECK(ca_conv.status == FilterStatus::kInfeasible);
        // The cone projection, by the brute-force oracle on rows -phat_j, h = 0.
        const RefRows rows = ReferenceRows(*ps, ca);
        std::vector<double> G, h(ca.m(), 0.0);
        for (const auto& ph : rows.phat) {
          G.push_back(-ph[0]);
          G.push_back(-ph[1]);
        }
        const safeqp_test::OracleResult o =
            safeqp_test::OracleSolve(2, ca.m(), G.data(), h.data(), ca.vc.data());
        REQUIRE(o.feasible);
        const double scale = std::max({1.0, std::hypot(ca.vc[0], ca.vc[1])});
        CHECK(std::hypot(ra.v_star[0] - o.x[0], ra.v_star[1] - o.x[1]) <= 1e-9 * scale);
        CHECK(rb.status == FilterStatus::kOk);
        CHECK(rb.d > 0.0);
        CHECK(WorstRpRow(*ps, cb, rb) <=
              1e-9 * std::max(1.0, ps->delta * MaxAbs(ReferenceRows(*ps, cb).a_s)));
        CHECK(cb_conv.status == FilterStatus::kOk);
      }
      CHECK(segments == 40);
    }
  }
}

TEST_CASE("Example 1: the conventional QP is infeasible and names both obstacles", "[filter]") {
  FilterParams p;
  p.type = FilterType::kConventional;
  p.barrier.D = 0.6;
  p.barrier.D_s = 1.0;
  p.barrier.alpha_c = 1.0;
  auto conv = SafetyFilter::Create(p, 2);
  REQUIRE(conv != nullptr);
  Config c;
  c.p = {0.0, 0.0};
  c.nb = {0.5, 0.5, -0.5, -0.5};
  c.vc = {1.0, -1.0};
  const FilterResult r = EvaluateFresh(*conv, c);
  REQUIRE(r.status == FilterStatus::kInfeasible);
  REQUIRE(r.conflict.size == 2);
  const int i0 = r.conflict.index[0], i1 = r.conflict.index[1];
  CHECK(std::min(i0, i1) == 0);
  CHECK(std::max(i0, i1) == 1);
  // The certificate, checked with the rows -phat_j^T v <= -a^o_j built here:
  // a^o_j = 1/|pt| - 1/D_s = sqrt(2) - 1 for both.
  const double ao = std::sqrt(2.0) - 1.0;
  const double w0 = r.conflict.weight[0], w1 = r.conflict.weight[1];
  CHECK(w0 > 0.0);
  CHECK(w1 > 0.0);
  // -phat_0 = [1, 1]/sqrt2, -phat_1 = -[1, 1]/sqrt2: w0 = w1 makes the rows cancel.
  CHECK(w0 == Approx(w1));
  CHECK(-(w0 + w1) * ao < 0.0);
  CHECK(r.v_star[0] == 0.0);
  CHECK(r.v_star[1] == 0.0);
}

TEST_CASE("Every filter reports singular when the agent coincides with a neighbour", "[filter]") {
  for (FilterType t : {FilterType::kConventional, FilterType::kRp, FilterType::kRprf}) {
    auto f = Make(kSecVIB, t);
    for (double offset : {0.0, 1e-13, -5e-13}) {
      Config c;
      c.p = {0.3, -0.2};
      c.nb = {2.0, 2.0, 0.3 + offset, -0.2, -1.0, 0.0};
      c.vc = {1.0, 1.0};
      const FilterResult r = EvaluateFresh(*f, c);
      INFO(ToString(t) << " offset " << offset);
      CHECK(r.status == FilterStatus::kSingular);
      CHECK(r.singular_neighbor == 1);
      CHECK(r.v_star[0] == 0.0);
      CHECK(r.v_star[1] == 0.0);
      CHECK(r.d == 0.0);
    }
  }
}

TEST_CASE("Filters return finite outputs and valid statuses on extreme inputs", "[filter]") {
  std::mt19937_64 rng(66);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  auto logu = [&](double lo, double hi) { return std::pow(10.0, lo + (hi - lo) * u(rng)); };
  auto sign = [&]() { return u(rng) < 0.5 ? -1.0 : 1.0; };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  for (const PaperSet* ps : kPaperSets) {
    for (FilterType t : {FilterType::kConventional, FilterType::kRp, FilterType::kRprf}) {
      auto f = Make(*ps, t);
      FilterWorkspace ws(24, ps->n_p);
      FilterState state;  // carried across calls: warm starts from odd sets too
      long failures = 0, invalid_inputs = 0;
      for (int i = 0; i < 20000; ++i) {
        double p[2] = {sign() * logu(-3, 6), sign() * logu(-3, 6)};
        const int m = std::uniform_int_distribution<int>(0, 24)(rng);
        std::vector<double> nb(2 * m);
        for (int j = 0; j < m; ++j) {
          const double r = logu(-11.5, 3), a = 2 * kPi * u(rng);
          nb[2 * j] = p[0] + r * std::cos(a);
          nb[2 * j + 1] = p[1] + r * std::sin(a);
          if (u(rng) < 0.05 && j > 0) {  // near-duplicate neighbours
            nb[2 * j] = nb[2 * j - 2] + 1e-14;
            nb[2 * j + 1] = nb[2 * j - 1];
          }
        }
        double vc[2] = {sign() * logu(-8, 8), sign() * logu(-8, 8)};
        if (u(rng) < 0.05) vc[0] = vc[1] = 0.0;
        bool bad_input = false;
        if (u(rng) < 0.02) {
          (u(rng) < 0.5 ? vc[0] : p[1]) = u(rng) < 0.5 ? nan : inf;
          bad_input = true;
        }
        if (u(rng) < 0.01) state.Reset();
        FilterResult r;
        f->Evaluate(p, nb.data(), m, vc, &state, &ws, &r);
        const bool finite = std::isfinite(r.v_star[0]) && std::isfinite(r.v_star[1]) &&
                            std::isfinite(r.d) && r.v_star.size() == 2 && r.d >= 0.0 &&
                            r.d <= ps->delta;  // d exactly within its bounds
        const int s = static_cast<int>(r.status);
        const bool valid = s >= 0 && s <= static_cast<int>(FilterStatus::kSolverFailure);
        // With finite input, RP and RPRF are always feasible (u = 0) and the
        // conventional QP is optimal or infeasible: never a solver failure.
        const bool no_failure = bad_input || r.status != FilterStatus::kSolverFailure;
        if (bad_input && r.status == FilterStatus::kSolverFailure) ++invalid_inputs;
        if (!(finite && valid && no_failure)) {
          ++failures;
          if (failures <= 3) {
            std::ostringstream os;
            os.precision(17);
            os << ps->name << " " << ToString(t) << ": status " << ToString(r.status) << ", v* = ["
               << r.v_star[0] << ", " << r.v_star[1] << "], d = " << r.d << "\n  p = [" << p[0]
               << ", " << p[1] << "], v_c = [" << vc[0] << ", " << vc[1] << "], m = " << m;
            for (int j = 0; j < m; ++j) os << " [" << nb[2 * j] << ", " << nb[2 * j + 1] << "]";
            FAIL_CHECK(os.str());
          }
        }
      }
      INFO(ps->name << " " << ToString(t));
      CHECK(failures == 0);
    }
  }
}

TEST_CASE(
    "Example 2 vs 3: RP is not Lipschitz where its active normals become parallel, "
    "RPRF is",
    "[filter]") {
  // Example 2/3 geometry: obstacles at +-[0.5, 0.5], v^c = [1, -1]. On the
  // segment between the obstacles the RP rows' normals are antiparallel; at
  // p* = (t*, t*) with 1/|p*-p2| + 1/|p*-p3| = 2/D_s their offsets cancel and
  // RP's d jumps from ~delta to 0. Approaching p* along the segment from the
  // origin, RP's |dv*|/|dp| across the segment grows without bound; RPRF's
  // stays bounded on the same probes.
  const PaperSet& ps = kExample3;
  auto rp = Make(ps, FilterType::kRp);
  auto rprf = Make(ps, FilterType::kRprf);
  Config c;
  c.nb = {0.5, 0.5, -0.5, -0.5};
  c.vc = {1.0, -1.0};
  auto f = [&](double t) {
    return 1.0 / std::hypot(0.5 - t, 0.5 - t) + 1.0 / std::hypot(0.5 + t, 0.5 + t) - 2.0 / ps.D_s;
  };
  double lo = 0.0, hi = 0.3;
  REQUIRE(f(lo) < 0.0);
  REQUIRE(f(hi) > 0.0);
  for (int i = 0; i < 200; ++i) (f(0.5 * (lo + hi)) < 0.0 ? lo : hi) = 0.5 * (lo + hi);
  const double t_star = lo;

  auto ratio = [&](const SafetyFilter& filt, double eps) {
    // Max |v*(a) - v*(b)| / |a - b| over 10 steps of eps/10 across the segment
    // (direction [1, -1]/sqrt2) at distance eps from p* towards the origin.
    const double s = std::sqrt(0.5);
    const double cx = t_star - eps * s, cy = t_star - eps * s, h = eps / 10.0;
    double best = 0.0;
    for (int k = -5; k < 5; ++k) {
      const FilterResult a = EvaluateFresh(filt, WithPosition(c, cx + k * h * s, cy - k * h * s));
      const FilterResult b =
          EvaluateFresh(filt, WithPosition(c, cx + (k + 1) * h * s, cy - (k + 1) * h * s));
      REQUIRE(a.status == FilterStatus::kOk);
      REQUIRE(b.status == FilterStatus::kOk);
      best = std::max(best, std::hypot(a.v_star[0] - b.v_star[0], a.v_star[1] - b.v_star[1]) / h);
    }
    return best;
  };
  double rp_prev = 0.0, rprf_max = 0.0;
  for (double eps : {1e-2, 1e-3, 1e-4, 1e-5, 1e-6}) {
    const double l_rp = ratio(*rp, eps), l_rprf = ratio(*rprf, eps);
    INFO("eps " << eps << ": RP " << l_rp << ", RPRF " << l_rprf);
    if (rp_prev > 0.0) CHECK(l_rp > 5.0 * rp_prev);  // ~1/eps
    rp_prev = l_rp;
    rprf_max = std::max(rprf_max, l_rprf);
    CHECK(l_rprf < 10.0);
  }
  CHECK(rp_prev > 1e5 * rprf_max);

  // The paper's maps over the safe region near p1 = 0 (Figures of Examples 2
  // and 3): RP's grid Lipschitz figure is an order of magnitude above RPRF's,
  // and refining the grid raises RP's while RPRF's settles.
  safeqp::GridSpec coarse{-0.2, 0.2, 81, -0.2, 0.2, 81};
  safeqp::GridSpec fine{-0.2, 0.2, 321, -0.2, 0.2, 321};
  const std::vector<double> nb = c.nb;
  const auto rp_c = safeqp::EvaluateMap(*rp, coarse, nb, {1.0, -1.0});
  const auto rp_f = safeqp::EvaluateMap(*rp, fine, nb, {1.0, -1.0});
  const auto rf_c = safeqp::EvaluateMap(*rprf, coarse, nb, {1.0, -1.0});
  const auto rf_f = safeqp::EvaluateMap(*rprf, fine, nb, {1.0, -1.0});
  INFO("RP " << rp_c.lipschitz << " -> " << rp_f.lipschitz << ", RPRF " << rf_c.lipschitz << " -> "
             << rf_f.lipschitz);
  CHECK(rp_f.lipschitz > 10.0 * rf_f.lipschitz);
  CHECK(rp_f.lipschitz > 1.2 * rp_c.lipschitz);
  CHECK(rf_f.lipschitz < 1.1 * rf_c.lipschitz);
}

TEST_CASE("Rprf v* is 1-Lipschitz in v^c (a projection)", "[filter]") {
  // For fixed p, [v*; d] is the projection of [v^c; delta] onto a convex
  // cone, so |v*(v1) - v*(v2)| <= |v1 - v2|. Braking depends on p only.
  for (const PaperSet* ps : kPaperSets) {
    SECTION(ps->name) {
      auto rprf = Make(*ps, FilterType::kRprf);
      ConfigGenerator gen(77);
      long compared = 0;
      for (int i = 0; i < 20000; ++i) {
        const Config c1 = gen.Make(*ps);
        Config c2 = c1;
        const double s = std::pow(10.0, gen.U(-8, 0)), a = gen.U(0, 2 * kPi);
        c2.vc = {c1.vc[0] + s * std::cos(a), c1.vc[1] + s * std::sin(a)};
        const FilterResult r1 = EvaluateFresh(*rprf, c1), r2 = EvaluateFresh(*rprf, c2);
        INFO(Describe(c1) << "\nsecond command [" << c2.vc[0] << ", " << c2.vc[1] << "]");
        REQUIRE(r1.status == r2.status);
        if (r1.status != FilterStatus::kOk) continue;
        ++compared;
        const double dv = std::hypot(r1.v_star[0] - r2.v_star[0], r1.v_star[1] - r2.v_star[1]);
        REQUIRE(dv <= s * (1.0 + 1e-6) + 1e-12);
      }
      CHECK(compared > 10000);
    }
  }
}

TEST_CASE("Evaluate and SolveQp perform no heap allocation", "[filter][alloc]") {
  const PaperSet& ps = kSecVIB;
  ConfigGenerator gen(88);
  std::vector<Config> configs;
  for (int i = 0; i < 1000; ++i) configs.push_back(gen.Make(ps));
  for (FilterType t : {FilterType::kConventional, FilterType::kRp, FilterType::kRprf}) {
    auto f = Make(ps, t);
    FilterWorkspace ws(6, ps.n_p);
    FilterState state;
    FilterResult r;
    f->Evaluate(configs[0].p.data(), configs[0].nb.data(), configs[0].m(), configs[0].vc.data(),
                &state, &ws, &r);
    long count = 0;
    {
      safeqp_test::ScopedAllocationCount counter;
      for (const Config& c : configs) {
        if (state.braked) state.Reset();
        f->Evaluate(c.p.data(), c.nb.data(), c.m(), c.vc.data(), &state, &ws, &r);
      }
      count = counter.count();
    }
    INFO(ToString(t));
    CHECK(count == 0);
  }
  // The counter does see allocations (a guard against a vacuous pass).
  long seen = 0;
  {
    safeqp_test::ScopedAllocationCount counter;
    std::vector<double>* v = new std::vector<double>(10);
    delete v;
    seen = counter.count();
  }
  CHECK(seen >= 2);

  std::vector<double> G = {1, 0, 0, 1, -1, -1};
  std::vector<double> h = {1, 1, 0.5};
  double q[2] = {3, 3};
  safeqp::QpResult qr;
  long qp_count = 0;
  {
    safeqp_test::ScopedAllocationCount counter;
    for (int i = 0; i < 1000; ++i) {
      q[0] = 3.0 - 0.006 * i;
      safeqp::SolveQp(2, 3, G.data(), h.data(), q, i % 2 ? &qr.active : nullptr, &qr);
    }
    qp_count = counter.count();
  }
  CHECK(qp_count == 0);
}

// --- One owner per parameter set: the basis built once, the barrier validated once.

using safeqp::BasisType;
using safeqp::PositiveBasis;
using safeqp::RegularPolygonBasis;

TEST_CASE("MakeBasis honours the position dimension", "[filter]") {
  FilterParams p;
  p.basis = BasisType::kPolygon;
  p.n_p = 7;
  const PositiveBasis poly = p.MakeBasis(2);
  REQUIRE(poly.rows.rows() == 7);
  REQUIRE(poly.rows.cols() == 2);
  // The regular heptagon's outward normals, rows k = 1..7 at angles 2 pi k / 7.
  for (int k = 0; k < 7; ++k) {
    CHECK(poly.rows(k, 0) == Approx(std::cos(2 * kPi * (k + 1) / 7)).margin(1e-15));
    CHECK(poly.rows(k, 1) == Approx(std::sin(2 * kPi * (k + 1) / 7)).margin(1e-15));
  }
  CHECK(poly.c_A == Approx(std::cos(2 * kPi / 7)));
  CHECK(p.MakeBasis(3).rows.size() == 0);  // a polygon is 2-D
  CHECK(p.MakeBasis(3).c_A == 0.0);

  p.basis = BasisType::kFibonacci;
  p.n_p = 13;
  CHECK(p.MakeBasis(3).rows.rows() == 13);
  CHECK(p.MakeBasis(3).rows.cols() == 3);
  CHECK(p.MakeBasis(2).rows.size() == 0);  // a sphere lattice is 3-D

  p.basis = BasisType::kExplicit;
  p.basis_rows = Eigen::MatrixXd(3, 2);
  p.basis_rows << 1, 0, -0.5, 0.8660254037844386, -0.5, -0.8660254037844386;
  p.c_A = 0.4;
  CHECK(p.MakeBasis(2).rows == p.basis_rows);
  CHECK(p.MakeBasis(2).c_A == 0.4);
  CHECK(p.MakeBasis(3).rows.size() == 0);  // rows of 2 entries
}

TEST_CASE("A basis is built and checked once per configuration, shared by its filters",
          "[filter]") {
  FilterParams p;
  p.basis = BasisType::kPolygon;
  p.n_p = 13;
  const std::shared_ptr<const safeqp::CheckedBasis> a = p.CheckedBasisFor(2);
  REQUIRE(a != nullptr);
  CHECK(p.CheckedBasisFor(2) == a);
  // Its check is CheckPositiveBasis of the rows MakeBasis builds (run here on its own).
  const PositiveBasis built = p.MakeBasis(2);
  const safeqp::BasisCheck direct = safeqp::CheckPositiveBasis(built.rows, built.c_A);
  CHECK(a->basis.rows == built.rows);
  CHECK(a->basis.c_A == built.c_A);
  CHECK(a->check.ok == direct.ok);
  CHECK(a->check.failures == direct.failures);
  // Another n_p, or another explicit entry, is another configuration.
  FilterParams q = p;
  q.n_p = 15;
  CHECK(q.CheckedBasisFor(2) != a);
  CHECK(q.CheckedBasisFor(2)->basis.rows.rows() == 15);
  FilterParams e;
  e.basis = BasisType::kExplicit;
  e.basis_rows = RegularPolygonBasis(9).rows;
  e.c_A = 0.5;
  FilterParams e2 = e;
  e2.basis_rows(3, 1) = std::nextafter(e2.basis_rows(3, 1), 2.0);
  CHECK(e.CheckedBasisFor(2) == e.CheckedBasisFor(2));
  CHECK(e2.CheckedBasisFor(2) != e.CheckedBasisFor(2));
  CHECK(e2.CheckedBasisFor(2)->basis.rows == e2.basis_rows);
  // Filters of one configuration use that one object (built once).
  auto f1 = safeqp::SafetyFilter::Create(p, 2);
  auto f2 = safeqp::SafetyFilter::Create(p, 2);
  REQUIRE(f1 != nullptr);
  REQUIRE(f2 != nullptr);
  CHECK(&f1->basis() == &a->basis);
  CHECK(&f2->basis() == &a->basis);
  // Other filters have no basis.
  p.type = FilterType::kRp;
  CHECK(safeqp::SafetyFilter::Create(p, 2)->basis().rows.size() == 0);
}

TEST_CASE("ValidateOwn is Validate without the barrier's problems", "[filter]") {
  FilterParams p;
  p.barrier.D = -1.0;
  p.barrier.alpha_c = 0.0;
  p.delta = 0.0;
  p.c_P = -1.0;
  p.c_K = 2.0;  // above 1/c_A of the default 11-gon: no warning
  const safeqp::Problems all = p.Validate(2), own = p.ValidateOwn(2);
  const safeqp::Problems barrier = p.barrier.Validate();
  REQUIRE(barrier.size() == 2);  // D and alpha_V.c
  REQUIRE(own.size() == 2);      // delta and c_P
  REQUIRE(all.size() == 4);
  CHECK(all[0].path == "D");
  CHECK(all[1].path == "alpha_V.c");
  CHECK(own[0].path == "delta");
  CHECK(own[1].path == "c_P");
  CHECK(all[2].path == own[0].path);
  CHECK(all[3].path == own[1].path);
  // A bad dimension is the one problem of both.
  REQUIRE(p.Validate(4).size() == 1);
  CHECK(p.Validate(4)[0].path.empty());
  CHECK(p.ValidateOwn(4).size() == 1);
}
