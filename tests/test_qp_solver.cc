// SolveQp (core/qp_solver.h) against the brute-force oracle of qp_oracle.h on
// random and deliberately degenerate instances, plus its own KKT conditions,
// infeasibility certificates, warm starts and input validation.
//
// Every random instance comes from a fixed-seed std::mt19937_64, so a failure
// reproduces; the failing instance is printed in full (%.17g).
//
// Tolerances, relative to xscale = max(1, |q|, |x*|):
//   solution vs oracle / known optimum   |x - x*|_2 <= 1e-7 xscale
// The solver may leave an inactive row violated by up to ~1e-12 scale, which
// on ill-conditioned instances (a row almost parallel to the edge it cuts)
// moves x by ~1e-7 xscale; hence 1e-7 rather than something tighter.
//   (also for every warm start: from the cold active set, the oracle's, and
//   a random set with out-of-range and repeated indices)
//   solver KKT (see CheckOptimal)        1e-9 relative residuals
// Statuses are compared exactly: every family is feasible or infeasible by
// construction, infeasible ones with a margin of at least 5% of the row scale.
#include <algorithm>
#include <array>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "qp_check.h"
#include "qp_oracle.h"
#include "safeqp/core/qp_solver.h"

namespace {

using safeqp::ActiveSet;
using safeqp::QpResult;
using safeqp::QpStatus;
using safeqp::SolveQp;
using safeqp_test::OracleResult;
using safeqp_test::OracleSolve;

constexpr double kPi = 3.14159265358979323846;

enum class Expect { kFeasible, kInfeasible };

struct Instance {
  std::string family;
  long index = 0;
  int n = 0;
  int m = 0;
  std::vector<double> G, h, q;
  Expect expect = Expect::kFeasible;
  bool has_known_x = false;  ///< The optimum is known by construction.
  std::array<double, 4> known_x{};
};

std::string Describe(const Instance& in) {
  std::ostringstream os;
  char buf[64];
  os << "instance #" << in.index << " family=" << in.family << " n=" << in.n << " m=" << in.m
     << " expect=" << (in.expect == Expect::kFeasible ? "feasible" : "infeasible") << "\n  q = [";
  for (int i = 0; i < in.n; ++i) {
    std::snprintf(buf, sizeof buf, "%s%.17g", i ? ", " : "", in.q[i]);
    os << buf;
  }
  os << "]\n";
  for (int k = 0; k < in.m; ++k) {
    os << "  G[" << k << "] = [";
    for (int i = 0; i < in.n; ++i) {
      std::snprintf(buf, sizeof buf, "%s%.17g", i ? ", " : "", in.G[k * in.n + i]);
      os << buf;
    }
    std::snprintf(buf, sizeof buf, "%.17g", in.h[k]);
    os << "]  h = " << buf << "\n";
  }
  return os.str();
}

double Norm(int n, const double* v) {
  double s = 0.0;
  for (int i = 0; i < n; ++i) s += v[i] * v[i];
  return std::sqrt(s);
}

double Dot(int n, const double* a, const double* b) {
  double s = 0.0;
  for (int i = 0; i < n; ++i) s += a[i] * b[i];
  return s;
}

// ---------------------------------------------------------------------------
// Instance families.

enum class Family {
  kGeneric,          // h = G x0 + slack, some slack zero
  kCone,             // h = 0: cones through the origin (like the filters' rows)
  kDuplicate,        // exact copies of rows
  kParallel,         // positive multiples: same hyperplane or redundant
  kAntiparallel,     // negative multiples forming slabs, some of width 0
  kAntiparallelGap,  // antiparallel pair with a gap: infeasible
  kRedundantActive,  // active rows that are positive combinations of others
  kFarkas,           // random infeasible set with a margin
  kZeroRow,          // a zero row with h >= 0 (feasible) or h < 0 (infeasible)
  kRprfShape,        // 3 vars: n_p rows [A^r_k, a^r_k], h = 0, 0 <= d <= delta
  kRpShape,          // 3 or 4 vars: rows [-phat_j, a_j], h = 0, 0 <= d <= delta
  kLarge,            // generic / cone with m in [15, 24]
};

const char* Name(Family f) {
  switch (f) {
    case Family::kGeneric:
      return "generic";
    case Family::kCone:
      return "cone";
    case Family::kDuplicate:
      return "duplicate";
    case Family::kParallel:
      return "parallel";
    case Family::kAntiparallel:
      return "antiparallel";
    case Family::kAntiparallelGap:
      return "antiparallel_gap";
    case Family::kRedundantActive:
      return "redundant_active";
    case Family::kFarkas:
      return "farkas";
    case Family::kZeroRow:
      return "zero_row";
    case Family::kRprfShape:
      return "rprf_shape";
    case Family::kRpShape:
      return "rp_shape";
    case Family::kLarge:
      return "large";
  }
  return "?";
}

class Generator {
 public:
  explicit Generator(std::uint64_t seed) : rng_(seed) {}

  double Uniform(double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng_); }
  int Int(int a, int b) { return std::uniform_int_distribution<int>(a, b)(rng_); }
  double Normal() { return normal_(rng_); }
  bool Coin(double p) { return Uniform(0.0, 1.0) < p; }
  std::mt19937_64& rng() { return rng_; }

  Instance Make(Family f, long index) {
    Instance in;
    in.family = Name(f);
    in.index = index;
    switch (f) {
      case Family::kGeneric:
        Generic(&in, Int(1, 4), Int(0, 14), false);
        break;
      case Family::kCone:
        Generic(&in, Int(1, 4), Int(1, 14), true);
        break;
      case Family::kDuplicate:
        Generic(&in, Int(1, 4), Int(1, 11), Coin(0.5));
        for (int c = Int(1, 3); c > 0; --c) CopyRow(&in, Int(0, in.m - 1), 1.0, 0.0);
        break;
      case Family::kParallel:
        Generic(&in, Int(1, 4), Int(1, 11), Coin(0.5));
        for (int c = Int(1, 3); c > 0; --c) {
          const int j = Int(0, in.m - 1);
          CopyRow(&in, j, Uniform(0.1, 10.0), Coin(0.5) ? 0.0 : Uniform(0.0, 1.0) * RowNorm(in, j));
        }
        break;
      case Family::kAntiparallel:
        Generic(&in, Int(1, 4), Int(1, 11), Coin(0.3));
        for (int c = Int(1, 3); c > 0; --c) Antiparallel(&in, Int(0, in.m - 1), false);
        break;
      case Family::kAntiparallelGap:
        Generic(&in, Int(1, 4), Int(1, 11), Coin(0.3));
        Antiparallel(&in, Int(0, in.m - 1), true);
        in.expect = Expect::kInfeasible;
        break;
      case Family::kRedundantActive:
        RedundantActive(&in, Int(1, 4));
        break;
      case Family::kFarkas:
        Farkas(&in, Int(1, 4), Int(0, 8));
        break;
      case Family::kZeroRow: {
        Generic(&in, Int(1, 4), Int(0, 10), Coin(0.5));
        const bool bad = Coin(0.5);
        std::vector<double> g(in.n, 0.0);
        AddRow(&in, g.data(), bad ? -Uniform(0.1, 2.0) : (Coin(0.5) ? 0.0 : Uniform(0.0, 2.0)));
        if (bad) in.expect = Expect::kInfeasible;
        break;
      }
      case Family::kRprfShape:
        RprfShape(&in);
        break;
      case Family::kRpShape:
        RpShape(&in);
        break;
      case Family::kLarge:
        if (Coin(0.15)) {
          Farkas(&in, Int(1, 4), Int(10, 19));
        } else {
          Generic(&in, Int(1, 4), Int(15, 24), Coin(0.3));
        }
        break;
    }
    Shuffle(&in);
    return in;
  }

 private:
  double Scale() {
    static const double kScales[] = {1e-2, 0.1, 1.0, 1.0, 1.0, 10.0, 1e2};
    return kScales[Int(0, 6)];
  }

  void RandomRow(int n, double* g) {
    const double s = Coin(0.3) ? std::pow(10.0, Uniform(-2.0, 2.0)) : 1.0;
    for (int i = 0; i < n; ++i) g[i] = s * Normal();
  }

  static double RowNorm(const Instance& in, int j) { return Norm(in.n, &in.G[j * in.n]); }

  static void AddRow(Instance* in, const double* g, double h) {
    in->G.insert(in->G.end(), g, g + in->n);
    in->h.push_back(h);
    ++in->m;
  }

  // h = G x0 + slack with slack >= 0, so x0 is feasible; cone: x0 = 0, h = 0.
  void Generic(Instance* in, int n, int m, bool cone) {
    in->n = n;
    const double sx = Scale();
    x0_.assign(n, 0.0);
    std::vector<double>& x0 = x0_;
    if (!cone) {
      for (double& v : x0) v = sx * Normal();
    }
    std::vector<double> g(n);
    for (int k = 0; k < m; ++k) {
      RandomRow(n, g.data());
      const double slack = (cone || Coin(0.25)) ? 0.0 : sx * Norm(n, g.data()) * Uniform(0.0, 2.0);
      AddRow(in, g.data(), Dot(n, g.data(), x0.data()) + slack);
    }
    const double sq = Scale();
    in->q.resize(n);
    for (int i = 0; i < n; ++i) in->q[i] = x0[i] + sq * Normal();
  }

  // Appends c * row j with right-hand side c * (h_j + extra).
  void CopyRow(Instance* in, int j, double c, double extra) {
    std::vector<double> g(in->n);
    for (int i = 0; i < in->n; ++i) g[i] = c * in->G[j * in->n + i];
    AddRow(in, g.data(), c * (in->h[j] + extra));
  }

  // Appends -c g_j. Feasible: the slab {h_j - s_j - w |g_j| <= g_j x <= h_j}
  // around the feasible x0 of Generic (s_j = h_j - g_j x0 >= 0), of width 0
  // (an equality) when s_j = w = 0. Gap: g_j x >= h_j + w |g_j| with w > 0,
  // the two half-spaces are separated (infeasible with margin w).
  void Antiparallel(Instance* in, int j, bool gap) {
    const int n = in->n;
    const double c = Uniform(0.1, 10.0);
    const double* gj = &in->G[j * n];
    const double gn = Norm(n, gj);
    std::vector<double> g(n);
    for (int i = 0; i < n; ++i) g[i] = -c * gj[i];
    if (gap) {
      AddRow(in, g.data(), -c * (in->h[j] + Uniform(0.05, 1.0) * gn * Scale()));
      return;
    }
    const double gx0 = Dot(n, gj, x0_.data());
    if (Coin(0.5)) in->h[j] = gx0;  // row j passes through x0: s_j = 0
    const double w = Coin(0.4) ? 0.0 : Uniform(0.0, 1.0) * gn * Scale();
    AddRow(in, g.data(), -c * (gx0 - w));
  }

  // x0 known: k independent rows active at x0, positive combinations of them
  // also through x0, others strictly slack; q = x0 + sum lambda_i g_i.
  void RedundantActive(Instance* in, int n) {
    in->n = n;
    const double sx = Scale();
    std::vector<double> x0(n);
    for (double& v : x0) v = sx * Normal();
    const int k = Int(1, n);
    std::vector<std::vector<double>> act(k, std::vector<double>(n));
    std::vector<double> q = x0;
    for (int a = 0; a < k; ++a) {
      RandomRow(n, act[a].data());
      AddRow(in, act[a].data(), Dot(n, act[a].data(), x0.data()));
      const double lam = Coin(0.2) ? 0.0 : Uniform(0.1, 2.0) * Scale() / Norm(n, act[a].data());
      for (int i = 0; i < n; ++i) q[i] += lam * act[a][i];
    }
    for (int r = Int(1, 3); r > 0; --r) {
      std::vector<double> g(n, 0.0);
      for (int a = 0; a < k; ++a) {
        const double c = (k == 1 || Coin(0.8)) ? Uniform(0.1, 3.0) : 0.0;
        for (int i = 0; i < n; ++i) g[i] += c * act[a][i];
      }
      if (Norm(n, g.data()) == 0.0) g = act[0];
      AddRow(in, g.data(), Dot(n, g.data(), x0.data()));
    }
    std::vector<double> g(n);
    for (int r = Int(0, 8); r > 0; --r) {
      RandomRow(n, g.data());
      AddRow(in, g.data(),
             Dot(n, g.data(), x0.data()) + sx * Norm(n, g.data()) * Uniform(0.1, 2.0));
    }
    in->q = q;
    in->has_known_x = true;
    for (int i = 0; i < n; ++i) in->known_x[i] = x0[i];
  }

  // k in [2, n+1] rows with sum_i w_i g_i = 0 and sum_i w_i h_i = -gamma < 0,
  // plus `extra` arbitrary rows.
  void Farkas(Instance* in, int n, int extra) {
    in->n = n;
    const int k = Int(2, n + 1);
    const double sh = Scale();
    std::vector<double> sum(n, 0.0), g(n), w(k);
    double wh = 0.0, wg = 0.0;
    for (int a = 0; a + 1 < k; ++a) {
      RandomRow(n, g.data());
      w[a] = Uniform(0.2, 2.0);
      const double ha = sh * Normal() * Norm(n, g.data());
      AddRow(in, g.data(), ha);
      for (int i = 0; i < n; ++i) sum[i] += w[a] * g[i];
      wh += w[a] * ha;
      wg += w[a] * Norm(n, g.data());
    }
    w[k - 1] = Uniform(0.2, 2.0);
    for (int i = 0; i < n; ++i) g[i] = -sum[i] / w[k - 1];
    const double gamma = Uniform(0.05, 1.0) * sh * wg;
    AddRow(in, g.data(), (-gamma - wh) / w[k - 1]);
    for (int r = extra; r > 0; --r) {
      RandomRow(n, g.data());
      AddRow(in, g.data(), sh * Normal() * Norm(n, g.data()));
    }
    in->q.resize(n);
    const double sq = Scale();
    for (double& v : in->q) v = sq * Normal();
    in->expect = Expect::kInfeasible;
  }

  void AddBounds(Instance* in, double delta) {
    std::vector<double> g(in->n, 0.0);
    g[in->n - 1] = -1.0;
    AddRow(in, g.data(), 0.0);
    g[in->n - 1] = 1.0;
    AddRow(in, g.data(), delta);
  }

  // [A^r_k, a_k] for the regular n_p-gon; a_k spread like the filters' phi
  // (|a| ~ c_P/delta), sometimes all positive (then the reshaped set is {0}
  // and the optimum is u = 0).
  void RprfShape(Instance* in) {
    static const int kNp[] = {5, 7, 11, 11, 11, 21};
    const int n_p = kNp[Int(0, 5)];
    const double delta = Coin(0.8) ? 100.0 : Uniform(1.0, 200.0);
    in->n = 3;
    const bool all_positive = Coin(0.1);
    const double amp = Uniform(0.1, 5.0) / delta;
    for (int k = 1; k <= n_p; ++k) {
      const double t = 2.0 * kPi * k / n_p;
      const double a = all_positive ? Uniform(0.0, amp) : Uniform(-amp, 0.3 * amp);
      const double g[3] = {std::cos(t), std::sin(t), a};
      AddRow(in, g, 0.0);
    }
    AddBounds(in, delta);
    const double vmax = Uniform(0.1, 5.0);
    in->q = {Uniform(-vmax, vmax), Uniform(-vmax, vmax), delta};
    if (all_positive) {
      in->has_known_x = true;
      in->known_x = {0.0, 0.0, 0.0, 0.0};
    }
  }

  // [-phat_j, a^s_j] rows of the RP filter in 2-D (3 vars) or 3-D (4 vars).
  void RpShape(Instance* in) {
    const int dim = Coin(0.7) ? 2 : 3;
    in->n = dim + 1;
    const double delta = 100.0;
    const int m = Int(1, 8);
    std::vector<double> g(in->n);
    for (int j = 0; j < m; ++j) {
      double norm = 0.0;
      for (int i = 0; i < dim; ++i) {
        g[i] = Normal();
        norm += g[i] * g[i];
      }
      norm = std::sqrt(norm);
      for (int i = 0; i < dim; ++i) g[i] /= norm;
      g[dim] = Uniform(-0.02, 0.02);
      AddRow(in, g.data(), 0.0);
    }
    AddBounds(in, delta);
    in->q.assign(in->n, 0.0);
    for (int i = 0; i < dim; ++i) in->q[i] = Uniform(-3.0, 3.0);
    in->q[dim] = delta;
  }

  void Shuffle(Instance* in) {
    std::vector<int> perm(in->m);
    for (int k = 0; k < in->m; ++k) perm[k] = k;
    std::shuffle(perm.begin(), perm.end(), rng_);
    std::vector<double> G(in->G.size()), h(in->m);
    for (int k = 0; k < in->m; ++k) {
      for (int i = 0; i < in->n; ++i) G[k * in->n + i] = in->G[perm[k] * in->n + i];
      h[k] = in->h[perm[k]];
    }
    in->G.swap(G);
    in->h.swap(h);
  }

  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_;
  std::vector<double> x0_;  ///< Feasible point of the last Generic instance.
};

// ---------------------------------------------------------------------------
// Checks. Each returns "" on success, else a description of the failure.

// Reference magnitude of row k's residual: max(|g_k| max(1, |x|, |q|), |h_k|).
double RowRef(const Instance& in, int k, double xn) {
  const double s = std::max({1.0, xn, Norm(in.n, in.q.data())});
  return std::max({Norm(in.n, &in.G[k * in.n]) * s, std::fabs(in.h[k]), 1e-300});
}

double XScale(const Instance& in, const double* x) {
  return std::max({1.0, Norm(in.n, in.q.data()), Norm(in.n, x)});
}

std::string Fmt(const char* what, double value, double limit) {
  std::ostringstream os;
  os.precision(6);
  os << what << ": " << value << " (limit " << limit << ")";
  return os.str();
}

bool Independent(const Instance& in, const ActiveSet& a) {
  if (a.size == 0) return true;
  Eigen::MatrixXd N(in.n, a.size);
  for (int c = 0; c < a.size; ++c) {
    const double* g = &in.G[a.index[c] * in.n];
    const double gn = Norm(in.n, g);
    for (int i = 0; i < in.n; ++i) N(i, c) = g[i] / gn;
  }
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(N);
  qr.setThreshold(1e-10);
  return qr.rank() == a.size;
}

// The solver's own KKT conditions at an optimum: valid active set, multipliers
// >= 0, stationarity x - q + G_A^T lambda = 0, complementarity g_A x = h_A,
// primal feasibility.
std::string CheckOptimal(const Instance& in, const QpResult& r) {
  const int n = in.n;
  if (r.active.size < 0 || r.active.size > n) return "active set larger than n";
  for (int c = 0; c < r.active.size; ++c) {
    const int k = r.active.index[c];
    if (k < 0 || k >= in.m) return "active index out of range";
    for (int d = 0; d < c; ++d) {
      if (r.active.index[d] == k) return "active index repeated";
    }
  }
  if (!Independent(in, r.active)) return "active rows linearly dependent";
  const double xn = Norm(n, r.x.data());
  double lam_max = 0.0;
  for (int c = 0; c < r.active.size; ++c) lam_max = std::max(lam_max, std::fabs(r.multiplier[c]));
  double stat[4] = {0, 0, 0, 0};
  double stat_ref = std::max(1.0, Norm(n, in.q.data()));
  for (int i = 0; i < n; ++i) stat[i] = r.x[i] - in.q[i];
  for (int c = 0; c < r.active.size; ++c) {
    const int k = r.active.index[c];
    const double lam = r.multiplier[c];
    if (!(lam >= -1e-10 * (1.0 + lam_max))) return Fmt("negative multiplier", lam, 0.0);
    for (int i = 0; i < n; ++i) stat[i] += lam * in.G[k * n + i];
    stat_ref = std::max(stat_ref, std::fabs(lam) * Norm(n, &in.G[k * n]));
    const double slack = Dot(n, &in.G[k * n], r.x.data()) - in.h[k];
    if (!(std::fabs(slack) <= 1e-9 * RowRef(in, k, xn))) {
      return Fmt("active row not tight (relative)", slack / RowRef(in, k, xn), 1e-9);
    }
  }
  const double stat_norm = Norm(n, stat);
  if (!(stat_norm <= 1e-9 * stat_ref)) {
    return Fmt("stationarity residual (relative)", stat_norm / stat_ref, 1e-9);
  }
  for (int k = 0; k < in.m; ++k) {
    const double v = (Dot(n, &in.G[k * n], r.x.data()) - in.h[k]) / RowRef(in, k, xn);
    if (!(v <= 1e-9)) return Fmt("primal violation (relative)", v, 1e-9);
  }
  return "";
}

// A Farkas certificate: w >= 0, sum w_k g_k ~ 0, sum w_k h_k < 0, and strong
// enough to exclude every x with |x| <= 1e6 xscale: a feasible x would satisfy
// (sum w g)^T x <= sum w h < 0, so |x| >= |sum w h| / |sum w g|.
std::string CheckCertificate(const Instance& in, const QpResult& r) {
  const int n = in.n;
  const auto& cs = r.conflict;
  if (cs.size < 1 || cs.size > n + 1) return "conflict set size out of range";
  double wg[4] = {0, 0, 0, 0};
  double wh = 0.0, wsum = 0.0, wabs = 0.0;
  for (int c = 0; c < cs.size; ++c) {
    const int k = cs.index[c];
    if (k < 0 || k >= in.m) return "conflict index out of range";
    const double w = cs.weight[c];
    if (!(w >= 0.0)) return Fmt("negative certificate weight", w, 0.0);
    wsum += w;
    for (int i = 0; i < n; ++i) wg[i] += w * in.G[k * n + i];
    wh += w * in.h[k];
    wabs += w * (Norm(n, &in.G[k * n]) + std::fabs(in.h[k]));
  }
  if (!(wsum > 0.0)) return "certificate weights all zero";
  const double wgn = Norm(n, wg);
  if (!(wgn <= 1e-9 * wabs)) return Fmt("sum w g not zero (relative)", wgn / wabs, 1e-9);
  if (!(wh < 0.0)) return Fmt("sum w h not negative", wh, 0.0);
  const double radius = wgn == 0.0 ? std::numeric_limits<double>::infinity() : -wh / wgn;
  const double need = 1e6 * std::max(1.0, Norm(n, in.q.data()));
  if (!(radius >= need)) return Fmt("certificate excludes only a ball of radius", radius, need);
  return "";
}

std::string StatusMismatch(const char* who, QpStatus got, bool want_feasible) {
  return std::string(who) + ": status " + safeqp::ToString(got) + ", expected " +
         (want_feasible ? "optimal" : "infeasible");
}

std::string SameX(const Instance& in, const char* what, const double* x, const double* ref,
                  double rel) {
  double d[4];
  for (int i = 0; i < in.n; ++i) d[i] = x[i] - ref[i];
  const double err = Norm(in.n, d);
  const double scale = XScale(in, ref);
  if (!(err <= rel * scale)) {
    std::ostringstream os;
    os.precision(17);
    os << what << ": |x - x_ref| = " << err << " > " << rel << " * " << scale << "\n  x     = [";
    for (int i = 0; i < in.n; ++i) os << (i ? ", " : "") << x[i];
    os << "]\n  x_ref = [";
    for (int i = 0; i < in.n; ++i) os << (i ? ", " : "") << ref[i];
    os << "]";
    return os.str();
  }
  return "";
}

std::string ActiveString(const ActiveSet& a) {
  std::ostringstream os;
  os << "{";
  for (int c = 0; c < a.size; ++c) os << (c ? "," : "") << a.index[c];
  os << "}";
  return os.str();
}

// Full check of one instance: cold solve vs oracle and construction, KKT or
// certificate, warm starts from the cold active set, the oracle's active set
// and a random (partly out-of-range, repeated) set.
std::string CheckInstance(const Instance& in, std::mt19937_64* rng, bool* feasible_out) {
  const int n = in.n, m = in.m;
  const double* G = in.G.empty() ? nullptr : in.G.data();
  const double* h = in.h.empty() ? nullptr : in.h.data();
  const OracleResult o = OracleSolve(n, m, G, h, in.q.data());
  const bool want_feasible = in.expect == Expect::kFeasible;
  *feasible_out = want_feasible;
  if (o.feasible != want_feasible) {
    return std::string("oracle disagrees with the construction (generator bug?): oracle ") +
           (o.feasible ? "feasible" : "infeasible");
  }
  QpResult r;
  SolveQp(n, m, G, h, in.q.data(), nullptr, &r);
  std::string e;
  if (want_feasible) {
    if (r.status != QpStatus::kOptimal) return StatusMismatch("cold", r.status, true);
    if (!(e = CheckOptimal(in, r)).empty()) return "cold KKT: " + e;
    if (!(e = SameX(in, "cold vs oracle", r.x.data(), o.x.data(), 1e-7)).empty()) return e;
    if (in.has_known_x &&
        !(e = SameX(in, "cold vs known optimum", r.x.data(), in.known_x.data(), 1e-7)).empty()) {
      return e;
    }
  } else {
    if (r.status != QpStatus::kInfeasible) return StatusMismatch("cold", r.status, false);
    if (!(e = CheckCertificate(in, r)).empty()) return "cold certificate: " + e;
  }

  ActiveSet warm_sets[3];
  warm_sets[0] = r.active;
  warm_sets[1].size = static_cast<int>(o.active.size());
  for (int c = 0; c < warm_sets[1].size; ++c) warm_sets[1].index[c] = o.active[c];
  std::uniform_int_distribution<int> size_dist(0, safeqp::kMaxQpVars);
  std::uniform_int_distribution<int> index_dist(-2, m + 3);
  warm_sets[2].size = size_dist(*rng);
  for (int c = 0; c < warm_sets[2].size; ++c) warm_sets[2].index[c] = index_dist(*rng);
  static const char* kWarmName[3] = {"warm(cold active set)", "warm(oracle active set)",
                                     "warm(random set)"};
  for (int w = 0; w < 3; ++w) {
    QpResult rw;
    SolveQp(n, m, G, h, in.q.data(), &warm_sets[w], &rw);
    const std::string who = std::string(kWarmName[w]) + " " + ActiveString(warm_sets[w]);
    if (want_feasible) {
      if (rw.status != QpStatus::kOptimal) return StatusMismatch(who.c_str(), rw.status, true);
      if (!(e = CheckOptimal(in, rw)).empty()) return who + " KKT: " + e;
      if (!(e = SameX(in, who.c_str(), rw.x.data(), o.x.data(), 1e-7)).empty()) return e;
    } else {
      if (rw.status != QpStatus::kInfeasible) return StatusMismatch(who.c_str(), rw.status, false);
      if (!(e = CheckCertificate(in, rw)).empty()) return who + " certificate: " + e;
    }
  }
  return "";
}

struct FamilyWeight {
  Family family;
  int weight;
};

// Runs `count` instances drawn from the weighted families; returns the number
// of failures (the first few are reported with the instance).
void RunRandomInstances(std::uint64_t seed, long count, const std::vector<FamilyWeight>& mix) {
  Generator gen(seed);
  std::mt19937_64 warm_rng(seed ^ 0x9e3779b97f4a7c15ULL);
  int total_weight = 0;
  for (const auto& fw : mix) total_weight += fw.weight;
  long failures = 0, feasible = 0, infeasible = 0;
  for (long i = 0; i < count; ++i) {
    int pick = gen.Int(0, total_weight - 1);
    Family f = mix[0].family;
    for (const auto& fw : mix) {
      if (pick < fw.weight) {
        f = fw.family;
        break;
      }
      pick -= fw.weight;
    }
    const Instance in = gen.Make(f, i);
    bool was_feasible = false;
    const std::string e = CheckInstance(in, &warm_rng, &was_feasible);
    (was_feasible ? feasible : infeasible)++;
    if (!e.empty()) {
      ++failures;
      if (failures <= 5) FAIL_CHECK(e << "\n" << Describe(in));
    }
  }
  INFO("seed " << seed << ": " << count << " instances, " << feasible << " feasible, " << infeasible
               << " infeasible");
  REQUIRE(failures == 0);
  CHECK(feasible > 0);
  CHECK(infeasible > 0);
}

const std::vector<FamilyWeight>& DefaultMix() {
  static const std::vector<FamilyWeight> mix = {
      {Family::kGeneric, 30},         {Family::kCone, 12},        {Family::kDuplicate, 8},
      {Family::kParallel, 8},         {Family::kAntiparallel, 8}, {Family::kAntiparallelGap, 3},
      {Family::kRedundantActive, 10}, {Family::kFarkas, 3},       {Family::kZeroRow, 2},
      {Family::kRprfShape, 10},       {Family::kRpShape, 6},      {Family::kLarge, 0},
  };
  return mix;
}

}  // namespace

TEST_CASE("SolveQp matches the brute-force oracle on 1e5 random and degenerate instances", "[qp]") {
  RunRandomInstances(20240611, 100000, DefaultMix());
}

TEST_CASE("SolveQp matches the oracle on instances with 15 to 24 rows", "[qp]") {
  RunRandomInstances(7, 1500, {{Family::kLarge, 1}});
}

TEST_CASE("SolveQp matches the oracle on 1e6 random and degenerate instances", "[qp][slow]") {
  std::vector<FamilyWeight> mix = DefaultMix();
  RunRandomInstances(99991, 1000000, mix);
  RunRandomInstances(12345, 20000, {{Family::kLarge, 1}});
}

TEST_CASE("Each degenerate family is solved exactly as the oracle says", "[qp]") {
  // Every family on its own, so a regression names the family that broke.
  const Family families[] = {
      Family::kGeneric,         Family::kCone,         Family::kDuplicate,
      Family::kParallel,        Family::kAntiparallel, Family::kAntiparallelGap,
      Family::kRedundantActive, Family::kFarkas,       Family::kZeroRow,
      Family::kRprfShape,       Family::kRpShape};
  std::uint64_t seed = 1000;
  for (Family f : families) {
    SECTION(Name(f)) {
      Generator gen(seed);
      std::mt19937_64 warm_rng(seed + 1);
      long failures = 0;
      for (long i = 0; i < 2000; ++i) {
        const Instance in = gen.Make(f, i);
        bool feasible = false;
        const std::string e = CheckInstance(in, &warm_rng, &feasible);
        if (!e.empty() && ++failures <= 3) FAIL_CHECK(e << "\n" << Describe(in));
      }
      REQUIRE(failures == 0);
    }
    ++seed;
  }
}

TEST_CASE("SolveQp regressions: feasible QPs once reported infeasible or not converged", "[qp]") {
  // Found by the random families and the filter tests; each is feasible.
  struct Case {
    const char* what;
    int n;
    std::vector<double> G, h, q;
    std::vector<int> warm;
    bool compare_x;  // false: the instance is ill-posed at the 1e-12 level
  };
  const std::vector<Case> cases = {
      {"cone with a long row: rounding of |g| |x| read as a violation (false infeasible)",
       4,
       {-2.1195187073870776,    0.89879907064063969,   -0.073366242125199987, -1.7692439750651561,
        0.79665082328842995,    0.36542620043721341,   -0.61283580310437524,  -2.2424885469875804,
        69.319585717314709,     67.911515851979203,    -0.79348518591580319,  58.285126576873971,
        0.00081023548514276014, 0.0065082543441271328, -0.019842322334092159, 0.013420687401999407,
        0.69219966333031158,    1.0860995655114123,    -0.97035663020101171,  -0.47202591478550965,
        0.18560512523705677,    -1.2524223319939654,   -1.4178754257023225,   0.56091500076156342,
        0.32451269785305104,    -1.3640557909778634,   -0.31909512361380088,  0.47065472286833615,
        1.8957328658035131,     0.11286448965322317,   -0.22265021121667009,  2.309646044191239,
        1.3780801374775309,     -1.4707312867050077,   2.5486974827577105,    -3.1201685263983157},
       {0, 0, 0, 0, 0, 0, 0, 0, 0},
       {-0.82868367933704923, -0.24983072832061137, -0.047924002969273682, 1.6831014063728842},
       {7, 0, 6, 8},
       true},
      {"RPRF shape, warm start: a long step along a nearly dependent row drifted x "
       "(false infeasible)",
       3,
       {-0.95949297361449737,
        0.28173255684142967,
        -0.00027212168968068361,
        -0.142314838273285,
        0.9898214418809328,
        -0.00056276558499028582,
        0,
        0,
        1,
        -0.65486073394528521,
        -0.75574957435425816,
        0.00032390059840751214,
        1,
        -1.1331077795295959e-15,
        -0.00054997913781428985,
        -0.65486073394528499,
        0.75574957435425827,
        -0.00044944091149581443,
        -0.14231483827328523,
        -0.98982144188093268,
        0.0001923997135965473,
        0.41541501300188644,
        0.90963199535451833,
        -0.00018446120101201012,
        0,
        0,
        -1,
        0.41541501300188605,
        -0.90963199535451855,
        -0.00085441040069261602,
        -0.95949297361449748,
        -0.28173255684142939,
        -0.00088249553748641807,
        0.84125353283118121,
        0.54064081745559756,
        -0.00028899124627180302,
        0.84125353283118121,
        -0.54064081745559744,
        -0.00092056023273273354},
       {0, 0, 100, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0},
       {0.20882033879652973, -3.3413281136611239, 100},
       {3, 4, 7},
       true},
      {"conventional filter, duplicate rows and |x| ~ 1e9: the duplicate swapped in and out "
       "(max iterations)",
       2,
       {-0.96423604826125986, 0.26504498341509752, -0.99133933199832214, 0.13132527872850763,
        0.8737620186569941, -0.4863537136205035, 0.8737620186569941, -0.4863537136205035},
       {-586063413.96019053, 1.4234535048370527, 1.4194880467127069, 1.4194880467127069},
       {-1145.7545784547817, -2.8348050223154056e-06},
       {},
       true},
      {"RPRF QP where P_w is empty by 8e-11: three rows dependent to 2e-12 (false infeasible)",
       3,
       {0.30901699437494745,
        0.95105651629515353,
        0.00053677104412808683,
        -0.80901699437494734,
        0.58778525229247325,
        0.0013093469596982992,
        -0.80901699437494756,
        -0.58778525229247303,
        3.9244043524557174e-05,
        0.30901699437494723,
        -0.95105651629515364,
        -0.0060883312787633724,
        1,
        -2.4492935982947064e-16,
        -0.00083347507579798722,
        0,
        0,
        -1,
        0,
        0,
        1},
       {0, 0, 0, 0, 0, 0, 100},
       {-0.79747167780976591, -1.227000367033201, 100},
       {},
       false},
  };
  for (const Case& c : cases) {
    INFO(c.what);
    Instance in;
    in.family = "regression";
    in.n = c.n;
    in.m = static_cast<int>(c.h.size());
    in.G = c.G;
    in.h = c.h;
    in.q = c.q;
    ActiveSet warm;
    warm.size = static_cast<int>(c.warm.size());
    for (int k = 0; k < warm.size; ++k) warm.index[k] = c.warm[k];
    const ActiveSet* warm_or_cold[2] = {nullptr, &warm};
    for (const ActiveSet* w : warm_or_cold) {
      QpResult r;
      SolveQp(in.n, in.m, in.G.data(), in.h.data(), in.q.data(), w, &r);
      REQUIRE(r.status == QpStatus::kOptimal);
      const std::string e = CheckOptimal(in, r);
      INFO(e);
      CHECK(e.empty());
    }
    if (c.compare_x) {
      std::mt19937_64 rng(5);
      bool feasible = false;
      const std::string e = CheckInstance(in, &rng, &feasible);
      CHECK(e.empty());
    }
  }
}

TEST_CASE("SolveQp with no rows returns the unconstrained minimiser x = q", "[qp]") {
  for (int n = 1; n <= safeqp::kMaxQpVars; ++n) {
    const double q[4] = {1.5, -2.0, 0.25, 1e3};
    QpResult r;
    SolveQp(n, 0, nullptr, nullptr, q, nullptr, &r);
    REQUIRE(r.status == QpStatus::kOptimal);
    CHECK(r.active.size == 0);
    for (int i = 0; i < n; ++i) CHECK(r.x[i] == q[i]);
  }
}

TEST_CASE("SolveQp rejects n outside [1, 4], m < 0 and non-finite input", "[qp]") {
  const double G[4] = {1.0, 0.0, 0.0, 1.0};
  const double h[2] = {0.0, 0.0};
  const double q[4] = {1.0, 1.0, 1.0, 1.0};
  QpResult r;
  r.status = QpStatus::kOptimal;
  SolveQp(0, 0, nullptr, nullptr, q, nullptr, &r);
  CHECK(r.status == QpStatus::kInvalidInput);
  r.status = QpStatus::kOptimal;
  SolveQp(5, 0, nullptr, nullptr, q, nullptr, &r);
  CHECK(r.status == QpStatus::kInvalidInput);
  r.status = QpStatus::kOptimal;
  SolveQp(2, -1, G, h, q, nullptr, &r);
  CHECK(r.status == QpStatus::kInvalidInput);

  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  for (double bad : {nan, inf, -inf}) {
    for (int where = 0; where < 3; ++where) {
      double Gb[4] = {1.0, 0.0, 0.0, 1.0};
      double hb[2] = {0.0, 0.0};
      double qb[2] = {1.0, 1.0};
      (where == 0 ? Gb[3] : where == 1 ? hb[1] : qb[0]) = bad;
      r.status = QpStatus::kOptimal;
      SolveQp(2, 2, Gb, hb, qb, nullptr, &r);
      INFO("bad value " << bad << " in " << (where == 0 ? "G" : where == 1 ? "h" : "q"));
      CHECK(r.status == QpStatus::kInvalidInput);
    }
  }
}

TEST_CASE("SolveQp ignores warm-start indices outside 0 .. m-1", "[qp]") {
  // Projection of (2, 2) onto {x <= 1, y <= 1} is (1, 1).
  const double G[4] = {1.0, 0.0, 0.0, 1.0};
  const double h[2] = {1.0, 1.0};
  const double q[2] = {2.0, 2.0};
  ActiveSet warm;
  warm.size = 4;
  warm.index = {2, -1, 7, 1000000};
  QpResult r;
  SolveQp(2, 2, G, h, q, &warm, &r);
  REQUIRE(r.status == QpStatus::kOptimal);
  CHECK(r.x[0] == Approx(1.0));
  CHECK(r.x[1] == Approx(1.0));
  CHECK(r.active.size == 2);
  // A corrupt size is clamped to the array, not read past it.
  for (int size : {-3, 5, 1000}) {
    warm.size = size;
    SolveQp(2, 2, G, h, q, &warm, &r);
    REQUIRE(r.status == QpStatus::kOptimal);
    CHECK(r.x[0] == Approx(1.0));
  }
}

TEST_CASE("SolveQp reaches the optimum from any warm set: adopted, continued, or refused", "[qp]") {
  // x <= 1, y <= 1, x + y <= 1.5; q = (2, 2): the projection is (0.75, 0.75)
  // with row 2 alone active (closed form: q - (q.g - 1.5) g / |g|^2, g = (1, 1)).
  const double G[6] = {1.0, 0.0, 0.0, 1.0, 1.0, 1.0};
  const double h[3] = {1.0, 1.0, 1.5};
  const double q[2] = {2.0, 2.0};
  struct Case {
    const char* what;
    ActiveSet warm;
  };
  auto set = [](std::initializer_list<int> rows) {
    ActiveSet a;
    for (int k : rows) a.index[a.size++] = k;
    return a;
  };
  const Case cases[] = {
      {"the optimal set (taken, nothing left to do)", set({2})},
      {"rows 0 and 1: multipliers >= 0, row 2 then violated (continued, a row dropped)",
       set({0, 1})},
      {"rows 2 and 0: row 0's multiplier is negative (refused)", set({2, 0})},
      {"a repeated row (refused)", set({0, 0})},
      {"three rows in the plane: dependent (refused)", set({0, 1, 2})},
  };
  for (const Case& c : cases) {
    INFO(c.what);
    QpResult r;
    SolveQp(2, 3, G, h, q, &c.warm, &r);
    REQUIRE(r.status == QpStatus::kOptimal);
    CHECK(r.x[0] == Approx(0.75).margin(1e-15));
    CHECK(r.x[1] == Approx(0.75).margin(1e-15));
    REQUIRE(r.active.size == 1);
    CHECK(r.active.index[0] == 2);
    CHECK(r.multiplier[0] == Approx(1.25).margin(1e-15));  // q - x = lambda (1, 1)
  }
}

TEST_CASE("SolveQp warm-started from the optimal active set takes fewer steps", "[qp]") {
  // On the RPRF-shaped family a warm start from the cold solve's active set
  // reaches the same x, and on average in fewer add/drop steps (it skips the
  // search; a single warm solve may still drop a row, so this is a mean).
  Generator gen(424242);
  long cold_steps = 0, warm_steps = 0;
  for (long i = 0; i < 5000; ++i) {
    const Instance in = gen.Make(Family::kRprfShape, i);
    QpResult cold, warm;
    SolveQp(in.n, in.m, in.G.data(), in.h.data(), in.q.data(), nullptr, &cold);
    REQUIRE(cold.status == QpStatus::kOptimal);
    SolveQp(in.n, in.m, in.G.data(), in.h.data(), in.q.data(), &cold.active, &warm);
    REQUIRE(warm.status == QpStatus::kOptimal);
    for (int k = 0; k < in.n; ++k) REQUIRE(warm.x[k] == Approx(cold.x[k]).margin(1e-9));
    cold_steps += cold.iterations;
    warm_steps += warm.iterations;
  }
  INFO("cold steps " << cold_steps << ", warm steps " << warm_steps);
  CHECK(warm_steps < cold_steps);
}

TEST_CASE("SolveQp reports kMaxIterations when the iteration limit is too small", "[qp]") {
  // Projection of (2, 2, 2) onto the negative orthant needs three adds.
  const double G[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  const double h[3] = {0, 0, 0};
  const double q[3] = {2, 2, 2};
  QpResult r;
  SolveQp(3, 3, G, h, q, nullptr, &r, 2);
  CHECK(r.status == QpStatus::kMaxIterations);
  SolveQp(3, 3, G, h, q, nullptr, &r, 3);
  CHECK(r.status == QpStatus::kOptimal);
  CHECK(r.iterations == 3);
}

TEST_CASE("SolveQp names both rows of an antiparallel pair with a gap", "[qp]") {
  // x <= -1 and -x <= -1 (x >= 1): infeasible, certificate w = (1, 1).
  const double G[2] = {1.0, -1.0};
  const double h[2] = {-1.0, -1.0};
  const double q[1] = {0.3};
  QpResult r;
  SolveQp(1, 2, G, h, q, nullptr, &r);
  REQUIRE(r.status == QpStatus::kInfeasible);
  REQUIRE(r.conflict.size == 2);
  CHECK(r.conflict.weight[0] > 0.0);
  CHECK(r.conflict.weight[1] > 0.0);
  CHECK(r.conflict.weight[0] * G[r.conflict.index[0]] +
            r.conflict.weight[1] * G[r.conflict.index[1]] ==
        Approx(0.0).margin(1e-15));
}

TEST_CASE("ToString names every QpStatus", "[qp]") {
  CHECK(std::string(safeqp::ToString(QpStatus::kOptimal)) == "optimal");
  CHECK(std::string(safeqp::ToString(QpStatus::kInfeasible)) == "infeasible");
  CHECK(std::string(safeqp::ToString(QpStatus::kMaxIterations)) == "max_iterations");
  CHECK(std::string(safeqp::ToString(QpStatus::kInvalidInput)) == "invalid_input");
}

namespace {

// One instance of tests/fixtures/qp/*.txt: lines "n N", "G ...", "h ...",
// "q ...", optional "expect optimal|infeasible|invalid_input", "x ..." (the known
// optimum) and "xtol T" (|x - x_ref| <= T max(1, |q|, |x_ref|), default 1e-12;
// larger only where the file derives it from core/qp_solver.h's accuracy
// statement); '#' starts a comment.
struct QpFixture {
  std::string path;
  Instance in;
  std::string expect;
  std::vector<double> x;
  double xtol = 1e-12;
};

QpFixture ReadQpFixture(const std::string& path) {
  QpFixture f;
  f.path = path;
  std::ifstream is(path);
  std::string line;
  while (std::getline(is, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    std::string key;
    ls >> key;
    std::vector<double>* dst = key == "G"   ? &f.in.G
                               : key == "h" ? &f.in.h
                               : key == "q" ? &f.in.q
                               : key == "x" ? &f.x
                                            : nullptr;
    if (key == "n") {
      ls >> f.in.n;
    } else if (key == "expect") {
      ls >> f.expect;
    } else if (key == "xtol") {
      ls >> f.xtol;
    } else if (dst != nullptr) {
      std::string tok;
      while (ls >> tok) dst->push_back(std::strtod(tok.c_str(), nullptr));
    }
  }
  f.in.m = static_cast<int>(f.in.h.size());
  f.in.family = path;
  return f;
}

// Row k of `in` multiplied by c[k] (with h_k): the same feasible set.
Instance ScaleRows(const Instance& in, const std::vector<double>& c) {
  Instance out = in;
  for (int k = 0; k < in.m; ++k) {
    for (int i = 0; i < in.n; ++i) out.G[k * in.n + i] *= c[k];
    out.h[k] *= c[k];
  }
  return out;
}

}  // namespace

TEST_CASE("SolveQp keeps its promises on every instance of tests/fixtures/qp", "[qp]") {
  const std::filesystem::path dir = std::filesystem::path(SAFEQP_SOURCE_DIR) / "tests/fixtures/qp";
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() != ".txt") continue;
    ++files;
    const QpFixture f = ReadQpFixture(entry.path().string());
    const Instance& in = f.in;
    INFO(f.path << "\n" << Describe(in));
    REQUIRE(in.n >= 1);
    REQUIRE(static_cast<int>(in.G.size()) == in.n * in.m);
    REQUIRE(static_cast<int>(in.q.size()) == in.n);
    ActiveSet warm;  // a warm start naming every row it can
    warm.size = std::min(in.m, safeqp::kMaxQpVars);
    for (int c = 0; c < warm.size; ++c) warm.index[c] = in.m - 1 - c;
    const ActiveSet* warm_or_cold[2] = {nullptr, &warm};
    for (const ActiveSet* w : warm_or_cold) {
      QpResult r;
      SolveQp(in.n, in.m, in.G.data(), in.h.data(), in.q.data(), w, &r);
      INFO((w ? "warm" : "cold") << ": status " << safeqp::ToString(r.status));
      CHECK(safeqp_test::CheckQpPromises(in.n, in.m, in.G.data(), in.h.data(), in.q.data(), r) ==
            "");
      if (f.expect == "infeasible") {
        CHECK(r.status == QpStatus::kInfeasible);
      } else if (f.expect == "invalid_input") {
        CHECK(r.status == QpStatus::kInvalidInput);
      } else if (f.expect == "optimal") {
        REQUIRE(r.status == QpStatus::kOptimal);
        if (!f.x.empty()) {
          REQUIRE(static_cast<int>(f.x.size()) == in.n);
          CHECK(SameX(in, "known optimum", r.x.data(), f.x.data(), f.xtol) == "");
        }
      }
    }
  }
  CHECK(files >= 8);
}

TEST_CASE("SolveQp never returns a violated optimum on QPs with entries from 1e-8 to 1", "[qp]") {
  // Random instances whose entries have random signs and magnitudes
  // 10^U(-8, 0) (15% zeros); many are infeasible and badly conditioned. Every
  // answer must keep the promises of qp_solver.h; infeasible answers must
  // carry a certificate (checked in CheckQpPromises).
  std::mt19937_64 rng(15);
  std::uniform_real_distribution<double> mag(-8.0, 0.0), u(0.0, 1.0);
  auto entry = [&]() {
    if (u(rng) < 0.15) return 0.0;
    const double v = std::pow(10.0, mag(rng));
    return u(rng) < 0.5 ? -v : v;
  };
  long optimal = 0, infeasible = 0, failures = 0;
  for (long t = 0; t < 200000; ++t) {
    const int n = 1 + static_cast<int>(rng() % 4);
    const int m = 1 + static_cast<int>(rng() % 8);
    std::vector<double> G(n * m), h(m), q(n);
    for (double& v : G) v = entry();
    for (double& v : h) v = entry();
    for (double& v : q) v = entry();
    QpResult r;
    SolveQp(n, m, G.data(), h.data(), q.data(), nullptr, &r);
    (r.status == QpStatus::kOptimal ? optimal : infeasible)++;
    const std::string e = safeqp_test::CheckQpPromises(n, m, G.data(), h.data(), q.data(), r);
    if (!e.empty() && ++failures <= 3) {
      Instance in;
      in.n = n;
      in.m = m;
      in.G = G;
      in.h = h;
      in.q = q;
      FAIL_CHECK(e << "\n" << Describe(in));
    }
  }
  INFO(optimal << " optimal, " << infeasible << " not optimal");
  CHECK(failures == 0);
  CHECK(optimal > 1000);
  CHECK(infeasible > 1000);
}

TEST_CASE("SolveQp is invariant under scaling each row and its h_k by 1e-250 .. 1e250", "[qp]") {
  // The violation and dependence tests are relative to |g_k| (file comment
  // of qp_solver.h), so a row and its right-hand side scaled by any c_k > 0
  // describe the same QP: same status, same x (to the oracle comparison's
  // 1e-7 xscale), multipliers scaled by 1 / c_k. Rows above 2^100 or below
  // 2^-100 are scaled back into range by a power of two inside the solver.
  Generator gen(777);
  std::mt19937_64 rng(778);
  std::uniform_real_distribution<double> expo(-250.0, 250.0);
  long compared = 0, failures = 0;
  for (long i = 0; i < 20000; ++i) {
    const Family fam = static_cast<Family>(i % 11);  // every family but kLarge
    const Instance in = gen.Make(fam, i);
    if (in.m == 0) continue;
    std::vector<double> c(in.m);
    for (double& v : c) v = std::pow(10.0, expo(rng));
    const Instance sc = ScaleRows(in, c);
    QpResult r0, r1;
    SolveQp(in.n, in.m, in.G.data(), in.h.data(), in.q.data(), nullptr, &r0);
    SolveQp(sc.n, sc.m, sc.G.data(), sc.h.data(), sc.q.data(), nullptr, &r1);
    std::string e;
    if (r0.status != r1.status) {
      e = std::string("status ") + safeqp::ToString(r0.status) + " became " +
          safeqp::ToString(r1.status);
    } else if (r0.status == QpStatus::kOptimal) {
      e = SameX(in, "scaled vs unscaled", r1.x.data(), r0.x.data(), 1e-7);
      if (e.empty())
        e = safeqp_test::CheckQpPromises(sc.n, sc.m, sc.G.data(), sc.h.data(), sc.q.data(), r1);
      // Same active set => multipliers scale by 1 / c_k.
      bool same_set = r0.active.size == r1.active.size;
      for (int a = 0; same_set && a < r0.active.size; ++a)
        same_set = r1.active.Contains(r0.active.index[a]);
      for (int a = 0; e.empty() && same_set && a < r1.active.size; ++a) {
        const int k = r1.active.index[a];
        double lam0 = 0.0;
        for (int b = 0; b < r0.active.size; ++b) {
          if (r0.active.index[b] == k) lam0 = r0.multiplier[b];
        }
        const double lam1 = r1.multiplier[a] * c[k];
        if (!(std::fabs(lam1 - lam0) <= 1e-6 * (1.0 + std::fabs(lam0)))) {
          e = Fmt("multiplier not scaled by 1/c_k", lam1 - lam0, 1e-6 * (1.0 + std::fabs(lam0)));
        }
      }
      ++compared;
    } else if (r0.status == QpStatus::kInfeasible) {
      e = safeqp_test::CheckQpPromises(sc.n, sc.m, sc.G.data(), sc.h.data(), sc.q.data(), r1);
    }
    if (!e.empty() && ++failures <= 3) FAIL_CHECK(e << "\n" << Describe(in));
  }
  CHECK(failures == 0);
  CHECK(compared > 5000);
}

TEST_CASE("SolveQp solves a QP scaled by 2^332 .. 2^664 (|g.x| up to 1e200) to the scaled answer",
          "[qp]") {
  // x* scales with (h, q) -> s (h, q); with s a power of two every residual
  // and tolerance scales exactly, so the answer is x* s and the same status,
  // although |g_k^T x| (up to ~1e200) squares to inf.
  Generator gen(4242);
  long failures = 0, compared = 0;
  for (long i = 0; i < 20000; ++i) {
    const Instance in = gen.Make(static_cast<Family>(i % 11), i);
    QpResult r0;
    SolveQp(in.n, in.m, in.G.data(), in.h.data(), in.q.data(), nullptr, &r0);
    if (Norm(in.n, in.q.data()) < 1.0) continue;  // xs = max(1, ...) would not scale
    for (const int k : {332, 531, 664}) {
      const double s = std::ldexp(1.0, k);
      Instance sc = in;
      for (double& v : sc.h) v *= s;
      for (double& v : sc.q) v *= s;
      QpResult r1;
      SolveQp(sc.n, sc.m, sc.G.data(), sc.h.data(), sc.q.data(), nullptr, &r1);
      std::string e;
      if (r0.status != r1.status) {
        e = std::string("2^") + std::to_string(k) + ": status " + safeqp::ToString(r0.status) +
            " became " + safeqp::ToString(r1.status);
      } else if (r0.status == QpStatus::kOptimal) {
        double back[4];
        for (int a = 0; a < in.n; ++a) back[a] = r1.x[a] / s;
        e = SameX(in, "scaled back", back, r0.x.data(), 1e-12);
        if (e.empty())
          e = safeqp_test::CheckQpPromises(sc.n, sc.m, sc.G.data(), sc.h.data(), sc.q.data(), r1);
        ++compared;
      }
      if (!e.empty() && ++failures <= 3) FAIL_CHECK(e << "\n" << Describe(in));
    }
  }
  CHECK(failures == 0);
  CHECK(compared > 1000);
}

TEST_CASE(
    "SolveQp scales rows of any exponent exactly: multipliers in closed form, +inf beyond range",
    "[qp]") {
  // Rows m 2^e x1 <= 0 (e from -1074, subnormal, to 1023) and x2 <= Q1/4 with
  // q = (Q1, Q1), Q1 = 1, 2^500, 2^1020: x = (0, Q1/4), multipliers
  // Q1 / (m 2^e) (long double, then rounded; +inf where that is beyond the
  // double range) and 3 Q1/4. A step of a size beyond the double range must
  // give neither a NaN multiplier nor a wrong one for the other row, and
  // |g^T q| beyond the double range must not hide a violated row.
  long failures = 0, cases = 0;
  for (int e = -1074; e <= 1023; ++e) {
    for (const double mant : {1.0, 1.5}) {
      if (e == -1074 && mant != 1.0) continue;  // not representable
      for (const int qe : {0, 500, 1020}) {
        const double g1 = std::ldexp(mant, e);
        const double Q1 = std::ldexp(1.0, qe);
        const double G[4] = {g1, 0.0, 0.0, 1.0};
        const double h[2] = {0.0, 0.25 * Q1};
        const double q[2] = {Q1, Q1};
        const long double lam_ld = static_cast<long double>(Q1) / static_cast<long double>(g1);
        const double lam_tiny =
            lam_ld > static_cast<long double>(std::numeric_limits<double>::max())
                ? std::numeric_limits<double>::infinity()
                : static_cast<double>(lam_ld);
        ActiveSet warm;
        warm.size = 2;
        warm.index[0] = 0;
        warm.index[1] = 1;
        const ActiveSet* starts[2] = {nullptr, &warm};
        for (const ActiveSet* w : starts) {
          ++cases;
          QpResult r;
          SolveQp(2, 2, G, h, q, w, &r);
          std::ostringstream e_os;
          if (r.status != QpStatus::kOptimal || r.active.size != 2) {
            e_os << "status " << safeqp::ToString(r.status) << " active " << r.active.size;
          } else if (r.x[0] != 0.0 || r.x[1] != 0.25 * Q1) {
            e_os << "x = (" << r.x[0] << ", " << r.x[1] << ")";
          } else {
            for (int c = 0; c < 2; ++c) {
              const double want = r.active.index[c] == 0 ? lam_tiny : 0.75 * Q1;
              const double got = r.multiplier[c];
              const bool ok =
                  std::isinf(want)
                      ? got == want
                      : std::fabs(got - want) <=
                            1e-15 * want + 4.0 * std::numeric_limits<double>::denorm_min();
              if (!ok)
                e_os << "multiplier of row " << r.active.index[c] << " " << got << ", want "
                     << want;
            }
          }
          if (!e_os.str().empty() && ++failures <= 3) {
            FAIL_CHECK((w ? "warm" : "cold")
                       << " e " << e << " m " << mant << " Q1 2^" << qe << ": " << e_os.str());
          }
        }
      }
    }
  }
  CHECK(failures == 0);
  CHECK(cases > 20000);
}
