// Exact neighbour culling (core/neighbor_culling.h) against independent references.
//
// 1. PhiUpperBound / global_phi_bound against dense sampling of
//      phi(K, a) = K a - sat(c_K (c_A - K)) (K a + c_P / delta)      [eq.chi.A_ia_i]
//    over the rectangle: the bound must be >= every sample (it is a supremum)
//    and within a small gap of a refined sampled maximum (it is tight). The
//    gap allowance is L h: L bounds |d phi / dK| (derived below) and h is the
//    final sampling step, so the check does not lean on the code's own case
//    analysis (breakpoints, vertex).
// 2. The main oracle: for random snapshots, every agent is evaluated with
//    CullingConfig::kExact and with kNone (every neighbour: the filter itself on
//    all rows) from the same FilterState (fresh, and warm from a previous
//    snapshot), and compared:
//      RPRF          bitwise (status, v*, d, active rows, iterations, a^r,
//                    resulting state), as core/neighbor_culling.h claims;
//      RP, conv.     status equal, v* and d within kQpAgreement = 1e-9 (why:
//                    see the comment at kQpAgreement);
//    and, independently of both runs, from positions and SPEC formulas alone:
//      - the culled RP / conventional solution satisfies every row (all
//        neighbours, not only the culled set) within the solver's documented
//        tolerance, and each reported active row (full numbering) is tight;
//      - an infeasible conventional result names rows (full numbering) that
//        conflict: the brute-force QP oracle (qp_oracle.h) finds them infeasible
//        and the reported weights are a Farkas certificate;
//      - the culled RPRF a^r equals max_j phi_kj over every neighbour.
// 3. Adversarial cases: edge of a dense crowd, a far agent straight ahead of
//    v^c, coincident agents, braked RPRF, no neighbour in the near set.
// 4. No heap allocation in Evaluate once warmed up (alloc_counter.h).
// 5. RPRF certificates (Evaluate's `cert` / `clock`): bitwise along
//    trajectories; a white-box check that no neighbour left out of a fresh
//    certificate can overtake its row bound within a relative move of rho
//    (sampled by projected gradient ascent, independent of PhiLipschitz);
//    adversarial moves of the most dangerous pair; the lifetime rule
//    2 x (clock advance) <= rho; PhiLipschitz against finite differences.
//
// Barrier reference (SPEC section 2): V = mu(|pt| - D_s) with
// mu(s) = 1/(s + D_s) (so V = 1/|pt|) or exp(-k s)/D_s, mu_0 = 1/D_s,
// alpha_V(r) = c r or c r + c3 r^3; a^o = alpha_V(V - mu_0).
// Random configurations come from fixed-seed std::mt19937_64 generators.
#include <algorithm>
#include <array>
#include <catch2/catch.hpp>
#include <cmath>
#include <functional>
#include <iomanip>
#include <limits>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "alloc_counter.h"
#include "qp_oracle.h"
#include "safeqp/core/barrier.h"
#include "safeqp/core/neighbor_culling.h"
#include "safeqp/core/qp_solver.h"
#include "safeqp/core/safety_filter.h"
#include "safeqp/core/spatial_index.h"

namespace {

using safeqp::AlphaFamily;
using safeqp::BarrierParams;
using safeqp::BasisType;
using safeqp::CullingCertificate;
using safeqp::CullingConfig;
using safeqp::CullingScratch;
using safeqp::CullingStats;
using safeqp::FilterParams;
using safeqp::FilterResult;
using safeqp::FilterState;
using safeqp::FilterStatus;
using safeqp::FilterType;
using safeqp::FilterWorkspace;
using safeqp::KdTree;
using safeqp::MuFamily;
using safeqp::NearCache;
using safeqp::NeighborCuller;
using safeqp::SafetyFilter;

constexpr double kPi = 3.14159265358979323846;
constexpr double kInf = std::numeric_limits<double>::infinity();

// RP / conventional agreement of the culled and unculled solutions.
// qp_solver.h documents that a returned optimum is the exact projection of q
// onto the intersection of its active rows (recomputed from the factor after
// every added row) and satisfies every other row to
//   eps_k = kFeasibilityTol (|g_k| xs + |h_k|),  xs = max(1, |q|_inf, |x|_inf).
// Here |g_k| <= sqrt(1 + a_s^2) ~ 1 and xs <= max(3, delta = 100) for RP
// (q = [v^c; delta]), so eps_k <= ~1e-10 (RP) and ~3e-12 (conventional).
// Both runs solve the same QP up to which rows are offered; when they end in
// the same active set the answers agree to rounding (~1e-14 xs). They can only
// end in different active sets through a row that is within eps_k of active,
// and moving one row of a projection by eps_k moves the solution by at most
// eps_k / sigma, sigma the smallest singular value of the unit active normals.
// 1e-9 therefore holds for sigma >= ~0.1, i.e. whenever the active normals
// are not within ~6 degrees of dependent, which random snapshots respect.
constexpr double kQpAgreement = 1e-9;
// Independent row check: the solver's tolerance, with 50% slack for the
// rounding of the rows recomputed here from positions.
constexpr double kRowSlack = 1.5;

// ---------------------------------------------------------------------------
// Independent formulas.

double RefAlpha(const BarrierParams& b, double r) {
  return b.alpha == AlphaFamily::kLinear ? b.alpha_c * r : b.alpha_c * r + b.alpha_c3 * r * r * r;
}

// a^o = alpha_V(V(pt) - mu_0) at distance dist.
double RefOffset(const BarrierParams& b, double dist) {
  const double V =
      b.mu == MuFamily::kInverse ? 1.0 / dist : std::exp(-b.mu_k * (dist - b.D_s)) / b.D_s;
  return RefAlpha(b, V - 1.0 / b.D_s);
}

// phi_kj of SPEC section 3 written out.
double RefPhi(double K, double a, double c_A, double c_K, double cp) {
  double s = c_K * (c_A - K);
  if (s < 0.0) s = 0.0;
  if (s > 1.0) s = 1.0;
  return K * a - s * (K * a + cp);
}

// |d phi / dK| <= L on every piece: K a has slope a; the middle piece
// c_K a K^2 + (a - c_K c_A a + c_K cp) K - c_K c_A cp has slope at most
// 2 c_K |a| + |a| + c_K c_A |a| + c_K cp <= (1 + 3 c_K) |a| + c_K cp for
// |K| <= 1; the last piece is constant.
double PhiSlopeK(double a_max_abs, double c_K, double cp) {
  return (1.0 + 3.0 * c_K) * a_max_abs + c_K * cp;
}

// A lower estimate of sup_{K in [lo, hi]} f(K): a grid of n points, then
// three rounds of refinement around the best local maxima of the grid. Also
// reports every sample through `sample` and the final step through *h.
double RefinedMax(const std::function<double(double)>& f, double lo, double hi, int n,
                  const std::function<void(double, double)>& sample, double* h) {
  struct Interval {
    double lo, hi;
  };
  std::vector<Interval> work = {{lo, hi}};
  double best = -kInf;
  double step = hi - lo;
  for (int round = 0; round < 4 && !work.empty(); ++round) {
    std::vector<std::pair<double, Interval>> cand;
    for (const Interval& iv : work) {
      const int pts = iv.hi > iv.lo ? n : 1;
      const double dk = pts > 1 ? (iv.hi - iv.lo) / (pts - 1) : 0.0;
      step = std::min(step, dk);
      std::vector<double> v(pts);
      for (int g = 0; g < pts; ++g) {
        const double K = g + 1 == pts ? iv.hi : iv.lo + g * dk;
        v[g] = f(K);
        sample(K, v[g]);
        best = std::max(best, v[g]);
      }
      for (int g = 0; g < pts; ++g) {
        const double left = g > 0 ? v[g - 1] : -kInf, right = g + 1 < pts ? v[g + 1] : -kInf;
        if (v[g] >= left && v[g] >= right && !(v[g] == left && v[g] == right)) {
          const double a = g > 0 ? iv.lo + (g - 1) * dk : iv.lo;
          const double b = g + 1 < pts ? iv.lo + (g + 1) * dk : iv.hi;
          cand.push_back({v[g], {std::max(a, iv.lo), std::min(b, iv.hi)}});
        }
      }
    }
    std::sort(cand.begin(), cand.end(),
              [](const auto& x, const auto& y) { return x.first > y.first; });
    work.clear();
    for (size_t c = 0; c < cand.size() && c < 8; ++c) work.push_back(cand[c].second);
  }
  *h = step;
  return best;
}

// ---------------------------------------------------------------------------
// Filter construction.

BarrierParams Barrier(double D, double D_s, MuFamily mu, double mu_k, AlphaFamily alpha, double c,
                      double c3) {
  BarrierParams b;
  b.D = D;
  b.D_s = D_s;
  b.mu = mu;
  b.mu_k = mu_k;
  b.alpha = alpha;
  b.alpha_c = c;
  b.alpha_c3 = c3;
  return b;
}

struct BarrierCase {
  const char* name;
  BarrierParams b;
};

const BarrierCase kBarriers[] = {
    {"Sec. VI-B (1/|pt|, 0.75 s)",
     Barrier(0.6, 0.65, MuFamily::kInverse, 1.0, AlphaFamily::kLinear, 0.75, 0.0)},
    {"Sec. VI-C (1/|pt|, 0.3 s)",
     Barrier(0.2, 0.3, MuFamily::kInverse, 1.0, AlphaFamily::kLinear, 0.3, 0.0)},
    {"exponential mu (k = 3), linear",
     Barrier(0.6, 0.65, MuFamily::kExponential, 3.0, AlphaFamily::kLinear, 0.75, 0.0)},
    {"1/|pt|, cubic alpha",
     Barrier(0.6, 0.65, MuFamily::kInverse, 1.0, AlphaFamily::kCubic, 0.75, 0.5)},
    {"exponential mu (k = 5), cubic alpha",
     Barrier(0.2, 0.3, MuFamily::kExponential, 5.0, AlphaFamily::kCubic, 0.3, 2.0)},
};

struct RprfShape {
  BasisType basis;
  int n_p;
  double c_K;  // <= 0: 1 / c_A
  double c_P;
};

const RprfShape kShapes2d[] = {
    {BasisType::kPolygon, 11, 1.0, 2.0 * std::sqrt(2.0)},  // the paper's
    {BasisType::kPolygon, 11, -1.0, 2.0 * std::sqrt(2.0)},
    {BasisType::kPolygon, 11, 5.0, 1.0},
    {BasisType::kPolygon, 5, 1.0, 2.5},
    {BasisType::kPolygon, 7, 2.0, 1.0},
};
const RprfShape kShapes3d[] = {
    {BasisType::kFibonacci, 13, 1.0, 2.0 * std::sqrt(2.0)},
    {BasisType::kFibonacci, 13, -1.0, 2.0},
    {BasisType::kFibonacci, 20, 5.0, 1.0},
};

FilterParams Params(FilterType type, const BarrierParams& b, double delta = 100.0) {
  FilterParams p;
  p.type = type;
  p.barrier = b;
  p.delta = delta;
  return p;
}

FilterParams RprfParams(const BarrierParams& b, const RprfShape& s, int dim, double delta = 100.0) {
  FilterParams p = Params(FilterType::kRprf, b, delta);
  p.basis = s.basis;
  p.n_p = s.n_p;
  p.c_P = s.c_P;
  p.c_K = s.c_K > 0 ? s.c_K : 1.0 / p.MakeBasis(dim).c_A;
  return p;
}

std::unique_ptr<SafetyFilter> Make(const FilterParams& p, int dim) {
  auto f = SafetyFilter::Create(p, dim);
  REQUIRE(f != nullptr);
  return f;
}

std::string Label(const SafetyFilter& f) {
  std::ostringstream os;
  const FilterParams& p = f.params();
  os << ToString(p.type) << " " << f.dim() << "-D";
  if (p.type == FilterType::kRprf) {
    os << " " << ToString(p.basis) << " n_p = " << p.n_p << ", c_A = " << f.basis().c_A
       << ", c_K = " << p.c_K << ", c_P = " << p.c_P;
  }
  os << ", delta = " << p.delta << ", D = " << p.barrier.D << ", D_s = " << p.barrier.D_s << ", mu "
     << ToString(p.barrier.mu) << ", alpha " << ToString(p.barrier.alpha);
  return os.str();
}

// ---------------------------------------------------------------------------
// 1. PhiUpperBound.

struct PhiCase {
  const char* name;
  int dim;
  RprfShape shape;
  double delta;
};

const PhiCase kPhiCases[] = {
    {"paper n_p = 11, c_K = 1, c_P = 2 sqrt 2, delta = 100",
     2,
     {BasisType::kPolygon, 11, 1.0, 2.0 * std::sqrt(2.0)},
     100.0},
    {"n_p = 11, c_K = 1/c_A", 2, {BasisType::kPolygon, 11, -1.0, 2.0 * std::sqrt(2.0)}, 100.0},
    {"n_p = 11, c_K = 5", 2, {BasisType::kPolygon, 11, 5.0, 2.0 * std::sqrt(2.0)}, 100.0},
    {"Example 3: n_p = 5, c_K = 1, c_P = 5/2", 2, {BasisType::kPolygon, 5, 1.0, 2.5}, 100.0},
    {"Sec. VI-C: c_P = 1", 2, {BasisType::kPolygon, 11, 1.0, 1.0}, 100.0},
    {"n_p = 7, c_K = 2, delta = 10 (c_P/delta = 0.28)",
     2,
     {BasisType::kPolygon, 7, 2.0, 2.8},
     10.0},
    {"3-D fibonacci n_p = 13, c_K = 1/c_A", 3, {BasisType::kFibonacci, 13, -1.0, 2.0}, 100.0},
};

struct PhiCheck {
  long samples = 0;
  double worst_excess = -kInf;  // max over samples of (phi - bound) / scale
  double worst_gap = 0.0;       // max over rectangles of (bound - sampled max) / allowance
};

// Checks PhiUpperBound over [K_lo, K_hi] x [a_lo, a_hi]: >= every sample, and
// <= the refined sampled maximum + L h. For a_hi < 0 the same for the fast
// path PhiUpperBoundNegative (with PhiPeak), which must also equal
// PhiUpperBound to rounding (header).
void CheckRectangle(const NeighborCuller& culler, double c_A, double c_K, double cp, double K_lo,
                    double K_hi, double a_lo, double a_hi, PhiCheck* out) {
  std::vector<std::pair<const char*, double>> bounds = {
      {"PhiUpperBound", culler.PhiUpperBound(K_lo, K_hi, a_lo, a_hi)}};
  if (a_hi < 0.0) {
    bounds.push_back({"PhiUpperBoundNegative",
                      culler.PhiUpperBoundNegative(K_lo, K_hi, a_lo, a_hi, culler.PhiPeak(a_lo),
                                                   culler.PhiPeak(a_hi))});
  }
  std::ostringstream what;
  what.precision(17);
  what << "K in [" << K_lo << ", " << K_hi << "], a in [" << a_lo << ", " << a_hi
       << "], c_A = " << c_A << ", c_K = " << c_K << ", c_P/delta = " << cp << ":";
  for (const auto& b : bounds) what << " " << b.first << " " << b.second;
  INFO(what.str());
  const double a_abs = std::max(std::fabs(a_lo), std::fabs(a_hi));
  for (const auto& b : bounds) REQUIRE(std::isfinite(b.second));
  if (bounds.size() == 2) {
    CHECK(std::fabs(bounds[0].second - bounds[1].second) <=
          1e-15 * (std::fabs(bounds[0].second) + cp + a_abs));
  }
  double excess = -kInf;
  auto upper = [&](double K, double a, double phi) {
    // The supremum must cover every point up to the rounding of phi at the
    // sample and at the bound's own argmax: ~4 eps (|K a| + c_P/delta + |phi|)
    // each, so 1e-15 relative to |phi| + |bound| + c_P/delta + max |a|.
    ++out->samples;
    for (const auto& b : bounds) {
      const double scale = std::fabs(phi) + std::fabs(b.second) + cp + a_abs;
      excess = std::max(excess, (phi - b.second) / scale);
      if (!(phi <= b.second + 1e-15 * scale)) {
        FAIL("phi(" << K << ", " << a << ") = " << phi << " exceeds " << b.first << " "
                    << b.second);
      }
    }
  };
  // (a) 2-D grid including interior a (phi is affine in a: a check, not an assumption).
  const int nK = 201, na = 9;
  for (int g = 0; g < nK; ++g) {
    const double K = g + 1 == nK ? K_hi : K_lo + (K_hi - K_lo) * g / (nK - 1);
    for (int l = 0; l < na; ++l) {
      const double a = l + 1 == na ? a_hi : a_lo + (a_hi - a_lo) * l / (na - 1);
      upper(K, a, safeqp::ReshapingTerm(K, a, c_A, c_K, cp));
    }
  }
  // (b) refined maxima along the edges a = a_lo, a_hi; also upper-checked.
  double lower = -kInf, h_max = 0.0;
  for (const double a : {a_lo, a_hi}) {
    double h = 0.0;
    const double m =
        RefinedMax([&](double K) { return safeqp::ReshapingTerm(K, a, c_A, c_K, cp); }, K_lo, K_hi,
                   1001, [&](double K, double phi) { upper(K, a, phi); }, &h);
    lower = std::max(lower, m);
    h_max = std::max(h_max, h);
  }
  // The independent formula agrees with ReshapingTerm (the definition used).
  for (int g = 0; g < 11; ++g) {
    const double K = K_lo + (K_hi - K_lo) * g / 10.0;
    const double a = a_lo + (a_hi - a_lo) * (g % 3) / 2.0;
    REQUIRE(safeqp::ReshapingTerm(K, a, c_A, c_K, cp) ==
            Approx(RefPhi(K, a, c_A, c_K, cp)).margin(1e-16));
  }
  const double L = PhiSlopeK(a_abs, c_K, cp);
  const double allowance = L * h_max + 1e-14 * (std::fabs(lower) + cp);
  INFO("refined sampled max " << lower << ", step " << h_max << ", allowance " << allowance);
  for (const auto& b : bounds) {
    INFO(b.first);
    CHECK(b.second <= lower + allowance);
    out->worst_gap = std::max(out->worst_gap, (b.second - lower) / allowance);
  }
  out->worst_excess = std::max(out->worst_excess, excess);
}

// ---------------------------------------------------------------------------
// 2. Snapshots.

enum class Layout { kUniform, kClustered, kCrowdAndStragglers, kRing, kLines };

const char* Name(Layout l) {
  switch (l) {
    case Layout::kUniform:
      return "uniform";
    case Layout::kClustered:
      return "clustered";
    case Layout::kCrowdAndStragglers:
      return "crowd + stragglers";
    case Layout::kRing:
      return "ring far from the origin";
    case Layout::kLines:
      return "agents on straight lines";
  }
  return "?";
}

struct World {
  int dim = 2, na = 0, no = 0;
  std::vector<double> pts;  // (na + no) x dim: agents, then obstacles
  std::vector<double> vc;   // na x dim
  int num() const { return na + no; }
  const double* p(int id) const { return &pts[static_cast<size_t>(id) * dim]; }
};

World MakeWorld(std::mt19937_64& rng, int dim, int na, int no, Layout layout, double D_s,
                double vmax = 3.0) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> g(0.0, 1.0);
  World w;
  w.dim = dim;
  w.na = na;
  w.no = no;
  const int num = na + no;
  const double spacing = D_s * (0.7 + 2.0 * u(rng));
  const double side = spacing * std::pow(std::max(num, 1), 1.0 / dim);
  w.pts.resize(static_cast<size_t>(num) * dim);
  const int nc = 1 + static_cast<int>(4 * u(rng));
  std::vector<double> centers(static_cast<size_t>(nc) * dim);
  for (double& c : centers) c = 2.0 * side * u(rng);
  const double sigma = 0.4 * spacing * std::pow(std::max(na / nc, 1), 1.0 / dim);
  for (int id = 0; id < num; ++id) {
    double* x = &w.pts[static_cast<size_t>(id) * dim];
    const bool obstacle = id >= na;
    if (layout == Layout::kRing) {
      // The circle swap's geometry: a ring of agents `spacing` apart (nodes
      // of the tree are thin arcs, boxes oriented), centred far from the
      // origin so that coordinates are large against the distances.
      const double kPi = 3.14159265358979323846;
      const double radius = na * spacing / (2.0 * kPi);
      const double t = 2.0 * kPi * (id + 0.1 * g(rng)) / std::max(na, 1);
      const double centre[3] = {337.1, -211.7, 45.3};
      const double rx = obstacle ? radius * (2.0 * u(rng) - 1.0) : radius * std::cos(t);
      const double ry = obstacle ? radius * (2.0 * u(rng) - 1.0) : radius * std::sin(t);
      x[0] = centre[0] + rx;
      x[1] = centre[1] + ry;
      if (dim == 3) x[2] = centre[2] + 0.3 * spacing * g(rng);
      continue;  // obstacles: anywhere in the ring's square
    }
    if (layout == Layout::kLines && !obstacle) {
      // Rows and columns of agents `spacing` apart with exactly equal
      // coordinates across each line (every third line a diagonal): nodes of
      // zero thickness, seen edge-on by the agents on the same line.
      const int lines = 1 + na / 25;
      const int line = id % lines, k = id / lines;
      const double offset = 3.5 * spacing * line;
      if (line % 3 == 0) {
        x[0] = k * spacing;
        x[1] = offset;
      } else if (line % 3 == 1) {
        x[0] = offset;
        x[1] = k * spacing;
      } else {
        x[0] = 0.6 * spacing * k;
        x[1] = offset + 0.8 * spacing * k;
      }
      if (dim == 3) x[2] = line % 2 == 0 ? 0.0 : offset;
      continue;
    }
    Layout l = obstacle ? Layout::kUniform : layout;
    if (l == Layout::kRing || l == Layout::kLines) l = Layout::kUniform;
    if (l == Layout::kCrowdAndStragglers) l = u(rng) < 0.85 ? Layout::kClustered : Layout::kUniform;
    if (l == Layout::kUniform) {
      for (int a = 0; a < dim; ++a)
        x[a] = (layout == Layout::kCrowdAndStragglers ? 6.0 : 1.0) * side * u(rng);
    } else {
      const int c = static_cast<int>(nc * u(rng)) % nc;
      for (int a = 0; a < dim; ++a)
        x[a] = centers[static_cast<size_t>(c) * dim + a] + sigma * g(rng);
    }
  }
  // Commands: random, zero, or aimed at the centroid (straight at the crowd).
  std::vector<double> centroid(dim, 0.0);
  for (int id = 0; id < num; ++id) {
    for (int a = 0; a < dim; ++a) centroid[a] += w.pts[static_cast<size_t>(id) * dim + a] / num;
  }
  w.vc.resize(static_cast<size_t>(na) * dim);
  for (int i = 0; i < na; ++i) {
    double dir[3] = {0, 0, 0}, n2 = 0.0;
    const double r = u(rng);
    if (r < 0.1) continue;  // zero command
    for (int a = 0; a < dim; ++a) {
      dir[a] = r < 0.4 ? centroid[a] - w.p(i)[a] : g(rng);
      n2 += dir[a] * dir[a];
    }
    const double mag = (u(rng) < 0.2 ? 1.0 : u(rng)) * vmax / std::sqrt(std::max(n2, 1e-300));
    for (int a = 0; a < dim; ++a) w.vc[static_cast<size_t>(i) * dim + a] = dir[a] * mag;
  }
  return w;
}

// The next snapshot: small moves of every point and command.
World Perturb(std::mt19937_64& rng, const World& w, double step) {
  std::normal_distribution<double> g(0.0, 1.0);
  World out = w;
  for (double& x : out.pts) x += step * g(rng);
  for (double& v : out.vc) v += 0.05 * g(rng);
  return out;
}

// Neighbour id of full row k for agent i (agents other than i, then obstacles).
int NeighborOfRow(int i, int k) { return k < i ? k : k + 1; }

// Row k (full numbering, neighbours then RP's bound rows) of agent i's QP,
// built from positions: g (nv entries) and h.
void RefRow(const SafetyFilter& f, const World& w, int i, int k, double* g, double* h) {
  const int n = w.dim;
  const int m_full = w.num() - 1;
  const bool rp = f.params().type == FilterType::kRp;
  const double delta = f.params().delta;
  if (k >= m_full) {  // RP bounds: -d <= 0, d <= delta
    for (int a = 0; a <= n; ++a) g[a] = 0.0;
    g[n] = k == m_full ? -1.0 : 1.0;
    *h = k == m_full ? 0.0 : delta;
    return;
  }
  const double* p = w.p(i);
  const double* x = w.p(NeighborOfRow(i, k));
  double d2 = 0.0;
  for (int a = 0; a < n; ++a) d2 += (p[a] - x[a]) * (p[a] - x[a]);
  const double dist = std::sqrt(d2);
  for (int a = 0; a < n; ++a) g[a] = (x[a] - p[a]) / dist;  // -phat
  const double ao = RefOffset(f.params().barrier, dist);
  if (rp) {
    g[n] = ao / delta;
    *h = 0.0;
  } else {
    *h = -ao;
  }
}

std::string DescribeAgent(const World& w, int i) {
  std::ostringstream os;
  os.precision(17);
  os << "agent " << i << " of " << w.na << " (+" << w.no << " obstacles, " << w.dim << "-D) at [";
  for (int a = 0; a < w.dim; ++a) os << (a ? ", " : "") << w.p(i)[a];
  os << "], v_c = [";
  for (int a = 0; a < w.dim; ++a) os << (a ? ", " : "") << w.vc[static_cast<size_t>(i) * w.dim + a];
  os << "]";
  return os.str();
}

struct Tally {
  long evaluations = 0;
  long status[5] = {0, 0, 0, 0, 0};
  long conflicts_checked = 0;
  long far_rows_binding = 0;   // RP / conv.: an active row outside the near set
  long live_certificates = 0;  // RPRF evaluations handed a live certificate
  double max_dv = 0.0, max_dd = 0.0;
  CullingStats stats;
  void Add(const Tally& o) {
    evaluations += o.evaluations;
    for (int s = 0; s < 5; ++s) status[s] += o.status[s];
    conflicts_checked += o.conflicts_checked;
    far_rows_binding += o.far_rows_binding;
    live_certificates += o.live_certificates;
    max_dv = std::max(max_dv, o.max_dv);
    max_dd = std::max(max_dd, o.max_dd);
    stats.Add(o.stats);
  }
  std::string Summary() const {
    std::ostringstream os;
    os << evaluations << " agent evaluations compared; statuses ok " << status[0] << ", infeasible "
       << status[1] << ", braking " << status[2] << ", singular " << status[3]
       << ", solver_failure " << status[4] << "; conflicts checked " << conflicts_checked
       << "; far rows binding " << far_rows_binding << "; live certificates " << live_certificates
       << "; max |dv*| " << max_dv << ", max |dd| " << max_dd
       << "\n  CullingStats (kExact): evaluations " << stats.evaluations << ", fallbacks "
       << stats.fallbacks << ", full_fallbacks " << stats.full_fallbacks << ", rows " << stats.rows
       << " (mean "
       << (stats.evaluations ? static_cast<double>(stats.rows) / stats.evaluations : 0.0)
       << "), added " << stats.added;
    return os.str();
  }
};

// Independent checks of one RP / conventional result in full numbering.
void CheckQpResult(const SafetyFilter& f, const World& w, int i, const FilterResult& r,
                   double radius, Tally* t) {
  const int n = w.dim;
  const bool rp = f.params().type == FilterType::kRp;
  const int nv = rp ? n + 1 : n;
  const int m_full = w.num() - 1;
  const int rows = m_full + (rp ? 2 : 0);
  const double* vc = &w.vc[static_cast<size_t>(i) * n];
  if (r.status == FilterStatus::kOk) {
    double u[4] = {0, 0, 0, 0};
    for (int a = 0; a < n; ++a) u[a] = r.v_star[a];
    if (rp) u[n] = r.d;
    double xs = 1.0;
    for (int a = 0; a < n; ++a) xs = std::max({xs, std::fabs(vc[a]), std::fabs(u[a])});
    if (rp) xs = std::max({xs, f.params().delta, std::fabs(u[n])});
    double worst = -kInf;
    int worst_row = -1;
    for (int k = 0; k < rows; ++k) {
      double g[4], h;
      RefRow(f, w, i, k, g, &h);
      double gx = 0.0, gg = 0.0;
      for (int a = 0; a < nv; ++a) {
        gx += g[a] * u[a];
        gg += g[a] * g[a];
      }
      const double rel = (gx - h) / (safeqp::kFeasibilityTol * (std::sqrt(gg) * xs + std::fabs(h)));
      if (rel > worst) {
        worst = rel;
        worst_row = k;
      }
    }
    INFO("worst row " << worst_row << ": violation " << worst << " x the solver tolerance");
    REQUIRE(worst <= kRowSlack);
    // Reported active rows are rows of the full numbering and are tight.
    for (int q = 0; q < r.active.size; ++q) {
      const int k = r.active.index[q];
      REQUIRE(k >= 0);
      REQUIRE(k < rows);
      double g[4], h;
      RefRow(f, w, i, k, g, &h);
      double gx = 0.0, gg = 0.0;
      for (int a = 0; a < nv; ++a) {
        gx += g[a] * u[a];
        gg += g[a] * g[a];
      }
      INFO("active row " << k);
      REQUIRE(std::fabs(gx - h) <= 1e-9 * (std::sqrt(gg) * xs + std::fabs(h)));
      if (k < m_full) {
        const double* x = w.p(NeighborOfRow(i, k));
        double d2 = 0.0;
        for (int a = 0; a < n; ++a) d2 += (x[a] - w.p(i)[a]) * (x[a] - w.p(i)[a]);
        if (d2 > radius * radius) ++t->far_rows_binding;
      }
    }
  } else if (r.status == FilterStatus::kInfeasible) {
    REQUIRE(!rp);
    // The named rows conflict: the brute-force oracle finds them infeasible and
    // the weights are a Farkas certificate (sum w g = 0, sum w h < 0).
    const int c = r.conflict.size;
    REQUIRE(c >= 2);
    std::vector<double> G(static_cast<size_t>(c) * n), h(c);
    double resid[3] = {0, 0, 0}, wh = 0.0, wscale = 0.0;
    for (int q = 0; q < c; ++q) {
      const int k = r.conflict.index[q];
      REQUIRE(k >= 0);
      REQUIRE(k < m_full);
      RefRow(f, w, i, k, &G[static_cast<size_t>(q) * n], &h[q]);
      const double wq = r.conflict.weight[q];
      REQUIRE(wq >= 0.0);
      for (int a = 0; a < n; ++a) resid[a] += wq * G[static_cast<size_t>(q) * n + a];
      wh += wq * h[q];
      wscale += wq * (1.0 + std::fabs(h[q]));
    }
    const safeqp_test::OracleResult o = safeqp_test::OracleSolve(n, c, G.data(), h.data(), vc);
    CHECK_FALSE(o.feasible);
    double rn = 0.0;
    for (int a = 0; a < n; ++a) rn += resid[a] * resid[a];
    CHECK(std::sqrt(rn) <= 1e-9 * wscale);
    CHECK(wh < 0.0);
    ++t->conflicts_checked;
  }
}

// Captures a^r after an RPRF evaluation (valid when the filter built it).
std::vector<double> CaptureAr(const SafetyFilter& f, const FilterWorkspace& ws) {
  const int n_p = static_cast<int>(f.basis().rows.rows());
  return std::vector<double>(ws.a_r.begin(), ws.a_r.begin() + n_p);
}

// a^r_k = max_j phi_kj over every neighbour of agent i.
std::vector<double> RefAr(const SafetyFilter& f, const World& w, int i) {
  const int n = w.dim;
  const int n_p = static_cast<int>(f.basis().rows.rows());
  const FilterParams& fp = f.params();
  const double cp = fp.c_P / fp.delta;
  std::vector<double> ar(n_p, -kInf);
  for (int id = 0; id < w.num(); ++id) {
    if (id == i) continue;
    double d2 = 0.0, e[3];
    for (int a = 0; a < n; ++a) {
      e[a] = w.p(id)[a] - w.p(i)[a];
      d2 += e[a] * e[a];
    }
    const double dist = std::sqrt(d2);
    const double as = RefOffset(fp.barrier, dist) / fp.delta;
    for (int k = 0; k < n_p; ++k) {
      double K = 0.0;
      for (int a = 0; a < n; ++a) K += f.basis().rows(k, a) * e[a] / dist;
      ar[k] = std::max(ar[k], RefPhi(K, as, f.basis().c_A, fp.c_K, cp));
    }
  }
  return ar;
}

// How the per-agent culling memory (NeighborCuller::Evaluate) is passed.
enum class Memory {
  kNull,     // nullptr
  kCarried,  // what the previous kExact evaluation of the agent left
  kGarbage,  // random ids (the agent itself, out of range, obstacles, ...): must not matter
};

const char* Name(Memory m) {
  return m == Memory::kNull      ? "memory null"
         : m == Memory::kCarried ? "memory carried"
                                 : "memory garbage";
}

// Everything the oracle needs for one filter on one world size.
struct Rig {
  const SafetyFilter& f;
  NeighborCuller exact, none;
  FilterWorkspace ws;
  CullingScratch scratch;
  CullingStats none_stats;
  std::vector<int> memory;  // na x exact.memory_size(), -1 for none
  Rig(const SafetyFilter& filter, double near_radius, int na, int no)
      : f(filter),
        exact(filter, CullingConfig{CullingConfig::Mode::kExact, near_radius}, na, no),
        none(filter, CullingConfig{CullingConfig::Mode::kNone, near_radius}, na, no),
        ws(std::max(na + no - 1, 0), static_cast<int>(filter.basis().rows.rows())),
        scratch(na + no, filter.dim(), static_cast<int>(filter.basis().rows.rows())),
        memory(static_cast<size_t>(na) * exact.memory_size(), -1) {}
  int* Memory(int i) { return &memory[static_cast<size_t>(i) * exact.memory_size()]; }
};

// Evaluates every agent of `w` with both modes from copies of states[i] and
// compares; states[i] is then replaced by the kNone state (the next snapshot's
// warm start). Returns nothing; failures are REQUIREs.
// The culled evaluation takes as hints the previous agent's memory (garbage
// with garbage memory) and, when `caches` is given, carries each agent's
// near-set cache.
void CompareSnapshot(Rig* rig, const World& w, std::vector<FilterState>* states, Tally* t,
                     const std::string& what, Memory memory = Memory::kCarried, unsigned seed = 1,
                     std::vector<CullingCertificate>* certs = nullptr, double clock = 0.0,
                     std::vector<NearCache>* caches = nullptr) {
  const SafetyFilter& f = rig->f;
  std::mt19937_64 garbage(seed);
  std::uniform_int_distribution<int> any_id(-3, w.num() + 3);
  const bool rprf = f.params().type == FilterType::kRprf;
  const int n = w.dim;
  const double cp = rprf ? f.params().c_P / f.params().delta : 0.0;
  KdTree tree;
  tree.Build(w.pts.data(), w.num(), n);
  for (int i = 0; i < w.na; ++i) {
    INFO(what << ", " << Name(memory) << "\n" << DescribeAgent(w, i));
    const double* vc = &w.vc[static_cast<size_t>(i) * n];
    FilterState s_ex = (*states)[i], s_no = (*states)[i];
    const bool latched = s_ex.braked;
    FilterResult r_ex, r_no;
    int* mem = memory == Memory::kNull ? nullptr : rig->Memory(i);
    if (memory == Memory::kGarbage) {
      for (int q = 0; q < rig->exact.memory_size(); ++q) {
        mem[q] = q == 0 ? i : any_id(garbage);
      }
    }
    std::vector<int> hint;
    if (memory == Memory::kGarbage) {
      for (int q = 0; q < rig->exact.memory_size(); ++q) hint.push_back(any_id(garbage));
    } else if (i > 0) {
      hint.assign(rig->Memory(i - 1), rig->Memory(i - 1) + rig->exact.memory_size());
    }
    CullingCertificate* cert = certs != nullptr ? &(*certs)[i] : nullptr;
    if (cert != nullptr && cert->valid && 2.0 * (clock - cert->clock) <= cert->rho) {
      ++t->live_certificates;
    }
    rig->exact.Evaluate(i, tree, w.pts.data(), vc, &s_ex, mem, &rig->ws, &rig->scratch, &r_ex,
                        &t->stats, cert, clock, hint.empty() ? nullptr : hint.data(),
                        caches != nullptr ? &(*caches)[i] : nullptr);
    if (caches != nullptr && !latched) {
      // The near set the culler used is the radius query's, id for id.
      std::vector<int> query;
      tree.RadiusQuery(&w.pts[static_cast<size_t>(i) * n],
                       rig->exact.near_radius() * rig->exact.near_radius(), i, &query);
      const int near_count = static_cast<int>(query.size());
      REQUIRE(static_cast<int>(rig->scratch.ids.size()) >= near_count);
      for (int q = 0; q < near_count; ++q) REQUIRE(rig->scratch.ids[q] == query[q]);
    }
    if (cert != nullptr) REQUIRE(cert->keep.size() <= static_cast<size_t>(safeqp::kMaxKeep));
    std::vector<double> ar_ex;
    if (rprf) ar_ex = CaptureAr(f, rig->ws);
    const long rows_before = rig->none_stats.rows;
    rig->none.Evaluate(i, tree, w.pts.data(), vc, &s_no, nullptr, &rig->ws, &rig->scratch, &r_no,
                       &rig->none_stats);
    REQUIRE(rig->none_stats.rows - rows_before == w.num() - 1);
    ++t->evaluations;
    ++t->status[static_cast<int>(r_no.status)];
    INFO("kExact: " << ToString(r_ex.status) << ", kNone: " << ToString(r_no.status));
    REQUIRE(r_ex.status == r_no.status);
    REQUIRE(r_ex.v_star.size() == n);
    if (r_no.status == FilterStatus::kSingular) {
      REQUIRE(r_ex.singular_neighbor == r_no.singular_neighbor);
    }
    if (rprf) {
      // Bitwise.
      for (int a = 0; a < n; ++a) REQUIRE(r_ex.v_star[a] == r_no.v_star[a]);
      REQUIRE(r_ex.d == r_no.d);
      REQUIRE(r_ex.active.size == r_no.active.size);
      for (int q = 0; q < r_no.active.size; ++q) {
        REQUIRE(r_ex.active.index[q] == r_no.active.index[q]);
      }
      REQUIRE(r_ex.iterations == r_no.iterations);
      REQUIRE(s_ex.braked == s_no.braked);
      REQUIRE(s_ex.warm.size == s_no.warm.size);
      for (int q = 0; q < s_no.warm.size; ++q) REQUIRE(s_ex.warm.index[q] == s_no.warm.index[q]);
      if (!latched && r_no.status != FilterStatus::kSingular && w.num() > 1) {
        const std::vector<double> ar_no = CaptureAr(f, rig->ws);
        REQUIRE(ar_ex == ar_no);
        const std::vector<double> ref = RefAr(f, w, i);
        for (size_t k = 0; k < ref.size(); ++k) {
          INFO("a^r_" << k << ": culled " << ar_ex[k] << ", reference " << ref[k]);
          REQUIRE(std::fabs(ar_ex[k] - ref[k]) <= 1e-12 * (std::fabs(ref[k]) + cp));
        }
      }
    } else {
      if (r_no.status == FilterStatus::kOk) {
        double dv = 0.0;
        for (int a = 0; a < n; ++a) dv = std::max(dv, std::fabs(r_ex.v_star[a] - r_no.v_star[a]));
        const double dd = std::fabs(r_ex.d - r_no.d);
        t->max_dv = std::max(t->max_dv, dv);
        t->max_dd = std::max(t->max_dd, dd);
        INFO(std::setprecision(17) << "v* differs by " << dv << ", d by " << dd);
        REQUIRE(dv <= kQpAgreement);
        REQUIRE(dd <= kQpAgreement);
        // The culled state's warm set is the culled result's active set, in
        // the full numbering.
        REQUIRE(s_ex.warm.size == r_ex.active.size);
        for (int q = 0; q < r_ex.active.size; ++q) {
          REQUIRE(s_ex.warm.index[q] == r_ex.active.index[q]);
        }
      }
      CheckQpResult(f, w, i, r_ex, rig->exact.near_radius(), t);
      if (r_no.status == FilterStatus::kInfeasible) CheckQpResult(f, w, i, r_no, 0.0, t);
    }
    (*states)[i] = s_no;
  }
}

// Fresh snapshot (memory null or empty), then a perturbed one warm-started
// from the first's kNone states with the memory the first left, then the same
// again with garbage memory.
void FreshAndWarm(Rig* rig, std::mt19937_64& rng, const World& w, Tally* t,
                  const std::string& what) {
  std::vector<FilterState> states(w.na);
  const bool null_first = rng() % 2 == 0;
  CompareSnapshot(rig, w, &states, t, what + " (fresh)",
                  null_first ? Memory::kNull : Memory::kCarried);
  const World w2 = Perturb(rng, w, 0.02 * rig->f.params().barrier.D_s);
  const std::vector<FilterState> warm = states;
  CompareSnapshot(rig, w2, &states, t, what + " (warm)", Memory::kCarried);
  states = warm;
  CompareSnapshot(rig, w2, &states, t, what + " (warm)", Memory::kGarbage,
                  static_cast<unsigned>(rng()));
}

struct OracleRun {
  FilterType type;
  int dim;
  int worlds_per_combo;
  std::vector<int> sizes;  // agent counts to draw from
  unsigned seed;
  int layout = -1;  // a Layout for every world (-1: drawn at random among the first four)
};

Tally RunOracle(const OracleRun& run) {
  std::mt19937_64 rng(run.seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Tally total;
  for (const BarrierCase& bc : kBarriers) {
    const double D_s = bc.b.D_s;
    for (const double near_radius : {0.0, D_s * (1.0 + 1e-3), 1.5 * D_s, 6.0 * D_s}) {
      for (int wn = 0; wn < run.worlds_per_combo; ++wn) {
        FilterParams fp = Params(run.type, bc.b);
        if (run.type == FilterType::kRprf) {
          if (run.dim == 2) {
            fp = RprfParams(bc.b, kShapes2d[static_cast<int>(5 * u(rng)) % 5], 2);
          } else {
            fp = RprfParams(bc.b, kShapes3d[static_cast<int>(3 * u(rng)) % 3], 3);
          }
        }
        auto f = Make(fp, run.dim);
        const int na = run.sizes[static_cast<size_t>(run.sizes.size() * u(rng)) % run.sizes.size()];
        const int no = u(rng) < 0.3 ? 0 : static_cast<int>(12 * u(rng));
        const Layout drawn = static_cast<Layout>(static_cast<int>(4 * u(rng)) % 4);
        const Layout layout = run.layout >= 0 ? static_cast<Layout>(run.layout) : drawn;
        const World w = MakeWorld(rng, run.dim, na, no, layout, D_s);
        REQUIRE_FALSE(safeqp::HasErrors(
            CullingConfig{CullingConfig::Mode::kExact, near_radius}.Validate(D_s)));
        Rig rig(*f, near_radius, na, no);
        std::ostringstream what;
        what << Label(*f) << " [" << bc.name << "], near_radius " << near_radius
             << " (R = " << rig.exact.near_radius() << "), " << Name(layout) << ", world " << wn;
        Tally t;
        FreshAndWarm(&rig, rng, w, &t, what.str());
        total.Add(t);
      }
    }
  }
  return total;
}

}  // namespace

// ---------------------------------------------------------------------------

TEST_CASE("PhiUpperBound is a tight supremum of phi over rectangles", "[culling]") {
  std::mt19937_64 rng(4242);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (const PhiCase& pc : kPhiCases) {
    const BarrierParams b = kBarriers[0].b;
    auto f = Make(RprfParams(b, pc.shape, pc.dim, pc.delta), pc.dim);
    const NeighborCuller culler(*f, CullingConfig{}, 10, 0);
    const double c_A = f->basis().c_A, c_K = f->params().c_K, cp = f->params().c_P / pc.delta;
    const double k1 = c_A - 1.0 / c_K;
    INFO(pc.name << " (" << Label(*f) << ")");
    if (pc.shape.basis == BasisType::kPolygon) {
      CHECK(c_A == Approx(std::cos(2.0 * kPi / pc.shape.n_p)).epsilon(1e-15));
    }
    if (pc.shape.c_K <= 0) CHECK(c_K * c_A == Approx(1.0).epsilon(1e-15));
    auto random_a = [&]() {
      const double mag = std::pow(10.0, -3.0 + 2.0 * u(rng));
      return u(rng) < 0.5 ? -mag : mag;
    };
    PhiCheck check;
    for (int t = 0; t < 160; ++t) {
      double K_lo, K_hi;
      const int kind = t % 6;
      const double w1 = 0.4 * u(rng), w2 = 0.4 * u(rng);
      switch (kind) {
        case 0:  // anywhere
          K_lo = -1.0 + 2.0 * u(rng);
          K_hi = -1.0 + 2.0 * u(rng);
          break;
        case 1:  // around c_A (the K a / quadratic breakpoint)
          K_lo = c_A - w1;
          K_hi = c_A + w2;
          break;
        case 2:  // around c_A - 1/c_K (the sat = 1 breakpoint)
          K_lo = k1 - w1;
          K_hi = k1 + w2;
          break;
        case 3:  // a point
          K_lo = K_hi = -1.0 + 2.0 * u(rng);
          break;
        case 4:  // the whole range
          K_lo = -1.0;
          K_hi = 1.0;
          break;
        default:  // narrow, inside the quadratic piece (vertex region)
          K_lo = std::max(k1, -1.0) + (c_A - std::max(k1, -1.0)) * u(rng);
          K_hi = K_lo + 0.05 * u(rng);
          break;
      }
      K_lo = std::min(std::max(K_lo, -1.0), 1.0);
      K_hi = std::min(std::max(K_hi, -1.0), 1.0);
      if (K_lo > K_hi) std::swap(K_lo, K_hi);
      double a_lo = random_a(), a_hi = random_a();
      if (t % 7 == 0) a_hi = a_lo;                                       // a single a
      if (t % 11 == 0) a_lo = -std::fabs(a_lo), a_hi = std::fabs(a_hi);  // straddles 0
      if (t % 3 == 1) a_lo = -std::fabs(a_lo), a_hi = -std::fabs(a_hi);  // culled: a < 0
      if (a_lo > a_hi) std::swap(a_lo, a_hi);
      CheckRectangle(culler, c_A, c_K, cp, K_lo, K_hi, a_lo, a_hi, &check);
    }
    INFO("samples " << check.samples << ", worst (phi - bound)/scale " << check.worst_excess
                    << ", worst gap / allowance " << check.worst_gap);
    CHECK(check.samples > 100000);
  }
}

TEST_CASE("PhiLowerBound is a tight infimum of phi over rectangles", "[culling]") {
  // Dense sampling (K grid of 2001 points, interior a too) is the reference:
  // the bound is at or below every sample, and within the grid's resolution
  // of the smallest one (phi is Lipschitz in K with constant <= |a| (1 + c_K)
  // + c_K c_P / delta).
  std::mt19937_64 rng(5151);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  long samples = 0;
  for (const PhiCase& pc : kPhiCases) {
    const BarrierParams b = kBarriers[0].b;
    auto f = Make(RprfParams(b, pc.shape, pc.dim, pc.delta), pc.dim);
    const NeighborCuller culler(*f, CullingConfig{}, 10, 0);
    const double c_A = f->basis().c_A, c_K = f->params().c_K, cp = f->params().c_P / pc.delta;
    INFO(pc.name << " (" << Label(*f) << ")");
    for (int t = 0; t < 120; ++t) {
      double K_lo = -1.0 + 2.0 * u(rng), K_hi = -1.0 + 2.0 * u(rng);
      if (t % 4 == 0) K_hi = K_lo + 0.01 * u(rng);  // narrow, as around a point
      K_hi = std::min(K_hi, 1.0);
      if (K_lo > K_hi) std::swap(K_lo, K_hi);
      auto random_a = [&]() {
        const double mag = std::pow(10.0, -3.0 + 2.0 * u(rng));
        return u(rng) < 0.5 ? -mag : mag;
      };
      double a_lo = random_a(), a_hi = random_a();
      if (t % 5 == 0) a_hi = a_lo;
      if (a_lo > a_hi) std::swap(a_lo, a_hi);
      const double lower = culler.PhiLowerBound(K_lo, K_hi, a_lo, a_hi);
      INFO(std::setprecision(17) << "K in [" << K_lo << ", " << K_hi << "], a in [" << a_lo << ", "
                                 << a_hi << "]: bound " << lower);
      const double scale = std::max(std::fabs(a_lo), std::fabs(a_hi)) + cp + std::fabs(lower);
      double smallest = kInf;
      const int nK = 2001, na = 5;
      for (int g = 0; g < nK; ++g) {
        const double K = g + 1 == nK ? K_hi : K_lo + (K_hi - K_lo) * g / (nK - 1);
        for (int h = 0; h < na; ++h) {
          const double a = h + 1 == na ? a_hi : a_lo + (a_hi - a_lo) * h / (na - 1);
          const double phi = safeqp::ReshapingTerm(K, a, c_A, c_K, cp);
          ++samples;
          smallest = std::min(smallest, phi);
          if (!(lower <= phi + 1e-15 * scale)) FAIL("phi(" << K << ", " << a << ") = " << phi);
        }
      }
      const double L = std::max(std::fabs(a_lo), std::fabs(a_hi)) * (1.0 + c_K) + c_K * cp;
      CHECK(lower >= smallest - L * (K_hi - K_lo) / (nK - 1) - 1e-15 * scale);
    }
  }
  CHECK(samples > 1000000);
}

TEST_CASE("global_phi_bound covers phi of every culled neighbour", "[culling]") {
  for (const PhiCase& pc : kPhiCases) {
    for (const BarrierCase& bc : kBarriers) {
      const double D_s = bc.b.D_s;
      for (const double near_radius : {0.0, D_s * (1.0 + 1e-3), 1.5 * D_s}) {
        auto f = Make(RprfParams(bc.b, pc.shape, pc.dim, pc.delta), pc.dim);
        const NeighborCuller culler(*f, CullingConfig{CullingConfig::Mode::kExact, near_radius}, 10,
                                    3);
        const double R = culler.near_radius();
        const double c_A = f->basis().c_A, c_K = f->params().c_K, cp = f->params().c_P / pc.delta;
        const double bound = culler.global_phi_bound();
        INFO(pc.name << " [" << bc.name << "], R = " << R << ": global bound " << bound);
        if (near_radius == 0.0)
          CHECK(R == std::max(3.0 * D_s, 4.0 * bc.b.D));
        else
          CHECK(R == near_radius);
        // Culled neighbours: r > R, so a = a^o(r) / delta in (alpha_V(-mu_0), a^o(R)] / delta.
        const double a_sup = RefOffset(bc.b, R) / pc.delta;
        const double a_inf = RefAlpha(bc.b, -1.0 / D_s) / pc.delta;
        std::vector<double> as = {a_sup, a_inf};
        for (double r = R * (1.0 + 1e-12); r < 1e5 * R; r *= 1.15) {
          as.push_back(RefOffset(bc.b, r) / pc.delta);
        }
        long violations = 0;
        std::string first;
        const double a_abs = std::max(std::fabs(a_sup), std::fabs(a_inf));
        auto cover = [&](double K, double a, double phi) {
          // Rounding allowance as in CheckRectangle.
          if (phi <= bound + 1e-15 * (std::fabs(phi) + std::fabs(bound) + cp + a_abs)) return;
          if (violations++ == 0) {
            std::ostringstream os;
            os.precision(17);
            os << "phi(" << K << ", " << a << ") = " << phi << " > bound " << bound;
            first = os.str();
          }
        };
        const int nK = 2001;
        for (const double a : as) {
          for (int g = 0; g < nK; ++g) {
            const double K = g + 1 == nK ? 1.0 : -1.0 + 2.0 * g / (nK - 1);
            cover(K, a, RefPhi(K, a, c_A, c_K, cp));
          }
        }
        // Tight: within L h of the refined maximum along a = a_sup and a = a_inf.
        double lower = -kInf, h_max = 0.0;
        for (const double a : {a_sup, a_inf}) {
          double h = 0.0;
          lower = std::max(
              lower, RefinedMax([&](double K) { return RefPhi(K, a, c_A, c_K, cp); }, -1.0, 1.0,
                                1001, [&](double K, double phi) { cover(K, a, phi); }, &h));
          h_max = std::max(h_max, h);
        }
        INFO(first);
        CHECK(violations == 0);
        const double L = PhiSlopeK(std::max(std::fabs(a_sup), std::fabs(a_inf)), c_K, cp);
        CHECK(bound <= lower + L * h_max + 1e-14 * (std::fabs(lower) + cp));
      }
    }
  }
}

TEST_CASE("Exact culling equals every-neighbour evaluation: conventional QP", "[culling]") {
  Tally t;
  t.Add(RunOracle({FilterType::kConventional, 2, 1, {1, 2, 6, 20, 60, 150, 500}, 101}));
  t.Add(RunOracle({FilterType::kConventional, 3, 1, {3, 30, 120, 300}, 102}));
  WARN("conventional: " << t.Summary());
  CHECK(t.status[static_cast<int>(FilterStatus::kInfeasible)] > 0);
  CHECK(t.status[static_cast<int>(FilterStatus::kOk)] > 0);
  CHECK(t.conflicts_checked > 0);
  CHECK(t.stats.fallbacks > 0);
  CHECK(t.status[static_cast<int>(FilterStatus::kSolverFailure)] == 0);
}

TEST_CASE("Exact culling equals every-neighbour evaluation: RP", "[culling]") {
  Tally t;
  t.Add(RunOracle({FilterType::kRp, 2, 1, {1, 2, 6, 20, 60, 150, 500}, 201}));
  t.Add(RunOracle({FilterType::kRp, 3, 1, {3, 30, 120, 300}, 202}));
  WARN("RP: " << t.Summary());
  CHECK(t.status[static_cast<int>(FilterStatus::kOk)] > 0);
  CHECK(t.stats.fallbacks > 0);
  CHECK(t.stats.added > 0);
  CHECK(t.far_rows_binding > 0);
  CHECK(t.status[static_cast<int>(FilterStatus::kSolverFailure)] == 0);
}

TEST_CASE("Exact culling equals every-neighbour evaluation bitwise: RPRF 2-D", "[culling]") {
  Tally t = RunOracle({FilterType::kRprf, 2, 1, {1, 2, 6, 20, 60, 150, 500}, 301});
  WARN("RPRF 2-D: " << t.Summary());
  CHECK(t.status[static_cast<int>(FilterStatus::kOk)] > 0);
  CHECK(t.status[static_cast<int>(FilterStatus::kBraking)] > 0);
  CHECK(t.stats.fallbacks > 0);
  CHECK(t.stats.added > 0);
}

TEST_CASE("Exact culling equals every-neighbour evaluation: agents on straight lines",
          "[culling]") {
  // Tree nodes of zero thickness seen edge-on (the 2-D search's end corners
  // coincide) and agents exactly in line with them.
  for (const FilterType type : {FilterType::kRp, FilterType::kRprf}) {
    for (const int dim : {2, 3}) {
      Tally t = RunOracle({type,
                           dim,
                           1,
                           {8, 40, 150},
                           503u + static_cast<unsigned>(dim),
                           static_cast<int>(Layout::kLines)});
      WARN(ToString(type) << " " << dim << "-D on lines: " << t.Summary());
      CHECK(t.status[static_cast<int>(FilterStatus::kOk)] > 0);
      if (type == FilterType::kRprf) CHECK(t.stats.fallbacks > 0);
    }
  }
}

TEST_CASE("Exact culling equals every-neighbour evaluation bitwise: RPRF 3-D fibonacci",
          "[culling]") {
  Tally t = RunOracle({FilterType::kRprf, 3, 1, {1, 4, 30, 120, 300}, 401});
  WARN("RPRF 3-D: " << t.Summary());
  CHECK(t.status[static_cast<int>(FilterStatus::kOk)] > 0);
  CHECK(t.stats.fallbacks > 0);
}

TEST_CASE("Exact culling equals every-neighbour evaluation on 500-agent snapshots",
          "[culling][slow]") {
  for (const FilterType type : {FilterType::kConventional, FilterType::kRp, FilterType::kRprf}) {
    for (const int dim : {2, 3}) {
      Tally t = RunOracle({type,
                           dim,
                           2,
                           {200, 500},
                           1000u + 10u * static_cast<unsigned>(type) + static_cast<unsigned>(dim)});
      WARN(ToString(type) << " " << dim << "-D, 500-agent snapshots: " << t.Summary());
      CHECK(t.status[static_cast<int>(FilterStatus::kSolverFailure)] == 0);
    }
  }
}

// ---------------------------------------------------------------------------
// 3. Adversarial cases.

namespace {

// Hexagonal (2-D) or cubic (3-D) crowd of `count` agents at `spacing`.
World Crowd(int dim, int count, double spacing) {
  World w;
  w.dim = dim;
  const int side = static_cast<int>(std::ceil(std::pow(count, 1.0 / dim)));
  for (int k = 0; w.na < count; ++k) {
    const int ix = k % side, iy = (k / side) % side, iz = k / (side * side);
    if (dim == 2) {
      w.pts.push_back(spacing * (ix + 0.5 * (iy % 2)));
      w.pts.push_back(spacing * iy * std::sqrt(3.0) / 2.0);
    } else {
      w.pts.push_back(spacing * ix);
      w.pts.push_back(spacing * iy);
      w.pts.push_back(spacing * iz);
    }
    ++w.na;
  }
  w.vc.assign(static_cast<size_t>(w.na) * dim, 0.0);
  return w;
}

void AddAgent(World* w, const std::vector<double>& p, const std::vector<double>& vc) {
  // Agents come before obstacles: insert at index na.
  w->pts.insert(w->pts.begin() + static_cast<long>(w->na) * w->dim, p.begin(), p.end());
  w->vc.insert(w->vc.end(), vc.begin(), vc.end());
  ++w->na;
}

void AddObstacle(World* w, const std::vector<double>& p) {
  w->pts.insert(w->pts.end(), p.begin(), p.end());
  ++w->no;
}

std::vector<std::unique_ptr<SafetyFilter>> AllFilters(const BarrierParams& b, int dim) {
  std::vector<std::unique_ptr<SafetyFilter>> out;
  out.push_back(Make(Params(FilterType::kConventional, b), dim));
  out.push_back(Make(Params(FilterType::kRp, b), dim));
  out.push_back(Make(RprfParams(b, dim == 2 ? kShapes2d[0] : kShapes3d[0], dim), dim));
  return out;
}

// Evaluates agent i with both modes from a fresh state; compares as the oracle does.
struct Pair {
  FilterResult ex, no;
  FilterState s_ex, s_no;
  CullingStats stats;
};

Pair EvaluateBoth(const SafetyFilter& f, const World& w, int i, double near_radius,
                  const FilterState& start = FilterState()) {
  Rig rig(f, near_radius, w.na, w.no);
  KdTree tree;
  tree.Build(w.pts.data(), w.num(), w.dim);
  Pair out;
  out.s_ex = out.s_no = start;
  const double* vc = &w.vc[static_cast<size_t>(i) * w.dim];
  rig.exact.Evaluate(i, tree, w.pts.data(), vc, &out.s_ex, nullptr, &rig.ws, &rig.scratch, &out.ex,
                     &out.stats);
  rig.none.Evaluate(i, tree, w.pts.data(), vc, &out.s_no, nullptr, &rig.ws, &rig.scratch, &out.no,
                    &rig.none_stats);
  // The full comparison as well.
  std::vector<FilterState> states(w.na, start);
  Tally t;
  World only = w;
  CompareSnapshot(&rig, only, &states, &t, Label(f));
  return out;
}

}  // namespace

TEST_CASE("Culling: an agent at the edge of a dense crowd", "[culling]") {
  const BarrierParams b = kBarriers[0].b;
  for (const int dim : {2, 3}) {
    for (const double spacing : {0.9 * b.D_s, 1.2 * b.D_s, 2.0 * b.D_s}) {
      World w = Crowd(dim, dim == 2 ? 400 : 343, spacing);
      // Edge agents: commands into the crowd, along its edge, and out of it.
      std::mt19937_64 rng(static_cast<unsigned>(dim * 100 + spacing * 1000));
      std::normal_distribution<double> g(0.0, 1.0);
      for (int i = 0; i < w.na; ++i) {
        for (int a = 0; a < dim; ++a) w.vc[static_cast<size_t>(i) * dim + a] = 1.5 * g(rng);
      }
      std::vector<double> edge(dim, -0.5 * spacing), into(dim, 3.0 / std::sqrt(dim));
      AddAgent(&w, edge, into);
      std::vector<double> along(dim, 0.0);
      along[1] = 3.0;
      edge[1] = 5.0 * spacing;
      AddAgent(&w, edge, along);
      AddObstacle(&w, std::vector<double>(dim, -3.0 * spacing));
      for (const auto& f : AllFilters(b, dim)) {
        for (const double near_radius : {0.0, b.D_s * 1.001}) {
          INFO(Label(*f) << ", spacing " << spacing << ", near_radius " << near_radius);
          const Pair last = EvaluateBoth(*f, w, w.na - 1, near_radius);
          (void)last;
        }
      }
    }
  }
}

TEST_CASE("Culling: a far agent straight ahead of v^c binds (RP, conventional, RPRF)",
          "[culling]") {
  const BarrierParams b = kBarriers[0].b;  // O_inf = -0.75 / 0.65 = -1.15 m/s
  for (const int dim : {2, 3}) {
    for (const auto& f : AllFilters(b, dim)) {
      for (const double near_radius : {0.0, 1.5 * b.D_s}) {
        World w;
        w.dim = dim;
        std::vector<double> zero(dim, 0.0), vc(dim, 0.0);
        vc[0] = 3.0;
        AddAgent(&w, zero, vc);  // agent 0 at the origin heading +x at 3 m/s
        // Near agents off to the side that do not block +x.
        std::vector<double> side(dim, 0.0);
        side[1] = 0.9;
        AddAgent(&w, side, zero);
        side[1] = -1.1;
        side[0] = -0.3;
        AddAgent(&w, side, zero);
        // Background crowd behind the agent.
        for (int k = 0; k < 60; ++k) {
          std::vector<double> p(dim, 0.0);
          p[0] = -20.0 - 0.8 * (k % 8);
          p[1] = 0.8 * (k / 8) - 3.0;
          AddAgent(&w, p, zero);
        }
        const NeighborCuller probe(*f, CullingConfig{CullingConfig::Mode::kExact, near_radius}, 1,
                                   0);
        const double R = probe.near_radius();
        std::vector<double> far(dim, 0.0);
        far[0] = R + 1.0;  // outside the near set, dead ahead
        AddAgent(&w, far, zero);
        const int far_row = w.na - 2;  // full numbering for agent 0
        INFO(Label(*f) << ", R = " << R);
        const Pair r = EvaluateBoth(*f, w, 0, near_radius);
        REQUIRE(r.no.status == FilterStatus::kOk);
        REQUIRE(r.ex.status == FilterStatus::kOk);
        if (f->params().type == FilterType::kRprf) {
          // The far agent raises a^r of the row facing +x: found by the search.
          CHECK(r.stats.fallbacks == 1);
          CHECK(r.stats.added >= 1);
        } else {
          // The far row binds: it is active in both answers, and the culled
          // answer satisfies it (CheckQpResult inside EvaluateBoth checked
          // every row independently).
          CHECK(r.no.active.Contains(far_row));
          CHECK(r.ex.active.Contains(far_row));
          CHECK(r.stats.fallbacks == 1);
          CHECK(r.stats.added >= 1);
          // v*_x is cut to -O(r) w (< 3) by the far row.
          CHECK(r.ex.v_star[0] < 2.0);
        }
      }
    }
  }
}

TEST_CASE("Culling: no neighbour within the near radius", "[culling]") {
  for (const BarrierCase& bc : kBarriers) {
    for (const int dim : {2, 3}) {
      World w;
      w.dim = dim;
      std::vector<double> p(dim, 0.0), vc(dim, 0.0);
      vc[0] = -2.0;
      vc[1] = 1.0;
      AddAgent(&w, p, vc);
      for (int k = 0; k < 25; ++k) {
        std::vector<double> q(dim, 0.0);
        const double ang = 2.0 * kPi * k / 25.0;
        q[0] = 10.0 * std::cos(ang);
        q[1] = 10.0 * std::sin(ang);
        AddAgent(&w, q, vc);
      }
      AddObstacle(&w, std::vector<double>(dim, 7.0));
      for (const auto& f : AllFilters(bc.b, dim)) {
        INFO(Label(*f) << " [" << bc.name << "]");
        EvaluateBoth(*f, w, 0, 0.0);
      }
      // A world of one agent: nothing to cull.
      World alone;
      alone.dim = dim;
      AddAgent(&alone, p, vc);
      for (const auto& f : AllFilters(bc.b, dim)) {
        INFO(Label(*f) << " alone");
        const Pair r = EvaluateBoth(*f, alone, 0, 0.0);
        CHECK(r.ex.status == FilterStatus::kOk);
        for (int a = 0; a < dim; ++a) CHECK(r.ex.v_star[a] == vc[a]);
      }
    }
  }
}

TEST_CASE("Culling: coincident agents give singular with the same full-numbering neighbour",
          "[culling]") {
  const BarrierParams b = kBarriers[0].b;
  for (const int dim : {2, 3}) {
    std::mt19937_64 rng(77 + dim);
    World w = MakeWorld(rng, dim, 200, 5, Layout::kClustered, b.D_s);
    // Agent 150 sits on agent 40 (and on agent 90 within 1e-13); agent 7 sits
    // on obstacle 2; agent 199 sits on agent 198.
    auto copy = [&](int dst, int src, double offset) {
      for (int a = 0; a < dim; ++a) {
        w.pts[static_cast<size_t>(dst) * dim + a] = w.pts[static_cast<size_t>(src) * dim + a];
      }
      w.pts[static_cast<size_t>(dst) * dim] += offset;
    };
    copy(150, 40, 0.0);
    copy(90, 40, 1e-13);
    copy(7, w.na + 2, 0.0);
    copy(199, 198, 0.0);
    struct Expect {
      int agent, neighbor_id;
    };
    // The first coincident neighbour in the full order (smallest id).
    const Expect expect[] = {{150, 40}, {40, 90}, {90, 40}, {7, w.na + 2}, {199, 198}, {198, 199}};
    for (const auto& f : AllFilters(b, dim)) {
      for (const double near_radius : {0.0, b.D_s * 1.001}) {
        for (const Expect& e : expect) {
          INFO(Label(*f) << ", agent " << e.agent << ", near_radius " << near_radius);
          const Pair r = EvaluateBoth(*f, w, e.agent, near_radius);
          REQUIRE(r.ex.status == FilterStatus::kSingular);
          REQUIRE(r.no.status == FilterStatus::kSingular);
          const int row = e.neighbor_id < e.agent ? e.neighbor_id : e.neighbor_id - 1;
          CHECK(r.no.singular_neighbor == row);
          CHECK(r.ex.singular_neighbor == row);
        }
      }
    }
  }
}

TEST_CASE("Culling: RPRF braking, geometric and latched, matches", "[culling]") {
  const BarrierParams b = kBarriers[0].b;
  for (const int dim : {2, 3}) {
    auto f = Make(RprfParams(b, dim == 2 ? kShapes2d[0] : kShapes3d[0], dim), dim);
    World w;
    w.dim = dim;
    std::vector<double> p(dim, 0.0), vc(dim, 0.0);
    vc[0] = 1.0;
    AddAgent(&w, p, vc);
    // Agent 0 enclosed by neighbours closer than D_s in every direction
    // (every a^s_j > 0 and every row of A^r faces one): P_w is empty.
    const int ring = dim == 2 ? 16 : 40;
    for (int k = 0; k < ring; ++k) {
      std::vector<double> q(dim, 0.0);
      if (dim == 2) {
        q[0] = 0.62 * std::cos(2.0 * kPi * k / ring);
        q[1] = 0.62 * std::sin(2.0 * kPi * k / ring);
      } else {  // Fibonacci sphere of radius 0.62
        const double z = 1.0 - (2.0 * k + 1.0) / ring, r = std::sqrt(1.0 - z * z);
        const double ph = kPi * (3.0 - std::sqrt(5.0)) * k;
        q[0] = 0.62 * r * std::cos(ph);
        q[1] = 0.62 * r * std::sin(ph);
        q[2] = 0.62 * z;
      }
      AddAgent(&w, q, vc);
    }
    for (int k = 0; k < 100; ++k) {  // far crowd
      std::vector<double> q(dim, 0.0);
      q[0] = 15.0 + 0.7 * (k % 10);
      q[1] = 0.7 * (k / 10);
      AddAgent(&w, q, vc);
    }
    for (const double near_radius : {0.0, b.D_s * 1.001}) {
      INFO(Label(*f) << ", near_radius " << near_radius);
      const Pair r = EvaluateBoth(*f, w, 0, near_radius);
      CHECK(r.ex.status == FilterStatus::kBraking);
      CHECK(r.s_ex.braked);
      CHECK(r.s_no.braked);
      // Latched: both stay braking from a braked state, wherever the agent is.
      FilterState braked;
      braked.braked = true;
      World free = w;
      for (int a = 0; a < dim; ++a) free.pts[a] = -30.0;
      const Pair l = EvaluateBoth(*f, free, 0, near_radius, braked);
      CHECK(l.ex.status == FilterStatus::kBraking);
      CHECK(l.no.status == FilterStatus::kBraking);
      CHECK(l.ex.d == 0.0);
      for (int a = 0; a < dim; ++a) CHECK(l.ex.v_star[a] == 0.0);
    }
  }
}

TEST_CASE("Culling: infeasible conventional QPs name their conflict rows in the full numbering",
          "[culling]") {
  // D_s = 1, alpha_V(s) = s: a^o = 1/|pt| - 1.
  BarrierParams b = Barrier(0.6, 1.0, MuFamily::kInverse, 1.0, AlphaFamily::kLinear, 1.0, 0.0);
  auto f = Make(Params(FilterType::kConventional, b), 2);
  SECTION("Example 1 of the paper, with a far wall of agents") {
    World w;
    w.dim = 2;
    AddAgent(&w, {0.0, 0.0}, {1.0, -1.0});
    for (int k = 0; k < 40; ++k) AddAgent(&w, {-30.0 + 0.1 * k, 10.0}, {0.0, 0.0});
    AddObstacle(&w, {0.5, 0.5});
    AddObstacle(&w, {-0.5, -0.5});
    for (const double near_radius : {0.0, 1.001}) {
      INFO("near_radius " << near_radius);
      const Pair r = EvaluateBoth(*f, w, 0, near_radius);
      REQUIRE(r.ex.status == FilterStatus::kInfeasible);
      // Both obstacles: full rows 40 and 41 (40 other agents, then obstacles).
      REQUIRE(r.ex.conflict.size == 2);
      CHECK(std::min(r.ex.conflict.index[0], r.ex.conflict.index[1]) == 40);
      CHECK(std::max(r.ex.conflict.index[0], r.ex.conflict.index[1]) == 41);
    }
  }
  SECTION("a conflict between a near row and a culled far row") {
    // Near neighbour at 0.3 on +x: v_x <= -(1/0.3 - 1) = -2.33. Far agent at
    // 5 on -x: -v_x + (1/5 - 1) <= 0, i.e. v_x >= -0.8. Infeasible, and with a
    // near radius of 1.001 the far row is found only by the certificate.
    World w;
    w.dim = 2;
    AddAgent(&w, {0.0, 0.0}, {0.5, 0.2});
    for (int k = 0; k < 30; ++k) AddAgent(&w, {20.0 + 0.5 * k, 20.0}, {0.0, 0.0});
    const int far_id = w.na;
    AddAgent(&w, {-5.0, 0.0}, {0.0, 0.0});
    AddObstacle(&w, {0.3, 0.0});
    const int obstacle_row = w.na - 1;  // first obstacle after the na - 1 other agents
    const int far_row = far_id - 1;
    for (const double near_radius : {0.0, 1.001}) {
      INFO("near_radius " << near_radius);
      const Pair r = EvaluateBoth(*f, w, 0, near_radius);
      REQUIRE(r.no.status == FilterStatus::kInfeasible);
      REQUIRE(r.ex.status == FilterStatus::kInfeasible);
      REQUIRE(r.ex.conflict.size == 2);
      CHECK(std::min(r.ex.conflict.index[0], r.ex.conflict.index[1]) == far_row);
      CHECK(std::max(r.ex.conflict.index[0], r.ex.conflict.index[1]) == obstacle_row);
      if (near_radius > 0.0) CHECK(r.stats.fallbacks == 1);
    }
  }
}

TEST_CASE("Culling: the scratch epoch wrapping around leaves no stale set membership",
          "[culling]") {
  const BarrierParams b = kBarriers[0].b;
  for (const int dim : {2, 3}) {
    std::mt19937_64 rng(31 + dim);
    const World w = MakeWorld(rng, dim, 150, 4, Layout::kCrowdAndStragglers, b.D_s);
    for (const auto& f : AllFilters(b, dim)) {
      Rig rig(*f, b.D_s * 1.001, w.na, w.no);
      std::vector<FilterState> states(w.na);
      Tally t;
      // Stamps from a first pass, then the epoch 40 evaluations before it wraps.
      CompareSnapshot(&rig, w, &states, &t, Label(*f) + " before the wrap");
      rig.scratch.epoch = std::numeric_limits<unsigned>::max() - 40u;
      std::fill(rig.scratch.stamp.begin(), rig.scratch.stamp.end(), 1u);  // stale marks
      CompareSnapshot(&rig, w, &states, &t, Label(*f) + " across the wrap");
      CHECK(rig.scratch.epoch < 1000u);
    }
  }
}

TEST_CASE("NeighborCuller::Evaluate does not allocate once warmed up", "[culling][alloc]") {
  const BarrierParams b = kBarriers[0].b;
  for (const int dim : {2, 3}) {
    std::mt19937_64 rng(555 + dim);
    const World w = MakeWorld(rng, dim, 300, 6, Layout::kCrowdAndStragglers, b.D_s);
    const World w2 = Perturb(rng, w, 0.05);
    for (const auto& f : AllFilters(b, dim)) {
      for (const double near_radius : {0.0, b.D_s * 1.001}) {
        Rig rig(*f, near_radius, w.na, w.no);
        KdTree tree;
        tree.Build(w.pts.data(), w.num(), dim);
        std::vector<FilterState> states(w.na);
        std::vector<CullingCertificate> certs(
            w.na, CullingCertificate(static_cast<int>(f->basis().rows.rows())));
        // Set up as core/simulator.cc does (copies of one prototype). The
        // header promises "Capacity reserved once; never reallocates".
        INFO("CullingCertificate copy: keep.capacity() = " << certs[0].keep.capacity());
        if (f->params().type == FilterType::kRprf) {
          CHECK(certs[0].keep.capacity() >= static_cast<size_t>(safeqp::kMaxKeep));
        }
        FilterResult r;
        CullingStats stats;
        double clock = 0.0;
        auto sweep = [&](const World& world, NeighborCuller& c) {
          clock += 0.3 * rig.exact.rho();  // certificates are used, then renewed
          for (int i = 0; i < world.na; ++i) {
            if (states[i].braked) states[i].Reset();
            c.Evaluate(i, tree, world.pts.data(), &world.vc[static_cast<size_t>(i) * dim],
                       &states[i], rig.Memory(i), &rig.ws, &rig.scratch, &r, &stats, &certs[i],
                       clock);
          }
        };
        sweep(w, rig.exact);  // warm-up
        sweep(w, rig.none);
        long count = 0;
        {
          safeqp_test::ScopedAllocationCount counter;
          sweep(w, rig.exact);
          sweep(w, rig.none);
          tree.Build(w2.pts.data(), w2.num(), dim);  // same size: no allocation either
          sweep(w2, rig.exact);
          sweep(w2, rig.none);
          count = counter.count();
        }
        INFO(Label(*f) << ", near_radius " << near_radius);
        CHECK(count == 0);
        CHECK(stats.evaluations == 6L * w.na);
      }
    }
  }
  long seen = 0;
  {
    safeqp_test::ScopedAllocationCount counter;
    auto* v = new std::vector<int>(3);
    delete v;
    seen = counter.count();
  }
  CHECK(seen >= 2);  // the counter is live
}

TEST_CASE("CullingConfig validates near_radius and picks the default radius", "[culling]") {
  const BarrierParams b = kBarriers[0].b;  // D = 0.6, D_s = 0.65
  CullingConfig c;
  CHECK(c.mode == CullingConfig::Mode::kExact);
  CHECK(c.Validate(b.D_s).empty());
  CHECK(c.Radius(b) == std::max(3.0 * 0.65, 4.0 * 0.6));
  for (const double bad : {-1.0, 0.65, 0.3, std::numeric_limits<double>::quiet_NaN(), kInf}) {
    c.near_radius = bad;
    INFO("near_radius " << bad);
    const safeqp::Problems p = c.Validate(b.D_s);
    REQUIRE(p.size() == 1);
    CHECK(p[0].path == "near_radius");
    CHECK_FALSE(p[0].warning);
  }
  c.near_radius = 0.651;
  CHECK(c.Validate(b.D_s).empty());
  CHECK(c.Radius(b) == 0.651);
  CHECK(std::string(ToString(CullingConfig::Mode::kExact)) == "exact");
  CHECK(std::string(ToString(CullingConfig::Mode::kNone)) == "none");
}

// ---------------------------------------------------------------------------
// RPRF certificates carried between evaluations (NeighborCuller::Evaluate's
// `cert` and `clock`, PhiLipschitz, rho).

TEST_CASE("PhiLipschitz bounds the change of phi_kj with the neighbour's offset", "[culling]") {
  std::mt19937_64 rng(8080);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> g(0.0, 1.0);
  for (const PhiCase& pc : kPhiCases) {
    for (const BarrierCase& bc : kBarriers) {
      auto f = Make(RprfParams(bc.b, pc.shape, pc.dim, pc.delta), pc.dim);
      const NeighborCuller culler(*f, CullingConfig{}, 10, 0);
      const FilterParams& fp = f->params();
      const double c_A = f->basis().c_A, cp = fp.c_P / fp.delta, D_s = bc.b.D_s;
      const int n = pc.dim, n_p = static_cast<int>(f->basis().rows.rows());
      INFO(pc.name << " [" << bc.name << "]");
      // Certificates stay away from the margin: R - 2 rho > D_s.
      CHECK(culler.rho() > 0.0);
      CHECK(culler.near_radius() - 2.0 * culler.rho() > D_s);
      CHECK(culler.max_rho() >= culler.rho());
      CHECK(culler.near_radius() - 2.0 * culler.max_rho() > D_s);
      auto phi = [&](const double* e, int k) {
        double r2 = 0.0;
        for (int a = 0; a < n; ++a) r2 += e[a] * e[a];
        const double r = std::sqrt(r2);
        double K = 0.0;
        for (int a = 0; a < n; ++a) K += f->basis().rows(k, a) * e[a] / r;
        return RefPhi(K, RefOffset(bc.b, r) / fp.delta, c_A, fp.c_K, cp);
      };
      double worst = 0.0;
      for (int t = 0; t < 3000; ++t) {
        const double r0 = D_s * (1.0 + 1e-3 + 9.0 * u(rng) * u(rng));
        const double step = std::pow(10.0, -7.0 + 5.0 * u(rng));
        double e1[3], e2[3], dir[3], dn = 0.0, sn = 0.0;
        for (int a = 0; a < n; ++a) {
          dir[a] = g(rng);
          dn += dir[a] * dir[a];
        }
        const double r1 = r0 + step + 0.2 * D_s * u(rng) * u(rng);
        double dstep[3];
        for (int a = 0; a < n; ++a) {
          e1[a] = dir[a] / std::sqrt(dn) * r1;
          dstep[a] = g(rng);
          sn += dstep[a] * dstep[a];
        }
        double moved = 0.0;
        for (int a = 0; a < n; ++a) {
          e2[a] = e1[a] + dstep[a] / std::sqrt(sn) * step;
          moved += (e2[a] - e1[a]) * (e2[a] - e1[a]);
        }
        moved = std::sqrt(moved);
        const double L = culler.PhiLipschitz(r0);
        for (int k = 0; k < n_p; ++k) {
          const double p1 = phi(e1, k), p2 = phi(e2, k);
          const double ratio = std::fabs(p1 - p2) / (L * moved + 1e-15 * (std::fabs(p1) + cp));
          worst = std::max(worst, ratio);
          if (!(ratio <= 1.0 + 1e-9)) {
            FAIL(std::setprecision(17)
                 << "r0 = " << r0 << ", |e1| = " << r1 << ", step " << moved << ", row " << k
                 << ": |dphi| = " << std::fabs(p1 - p2) << " > L(r0) step = " << L * moved);
          }
        }
      }
      INFO("worst |dphi| / (L step) " << worst);
      CHECK(worst > 0.0);
    }
  }
}

namespace {

// A trajectory: every agent moves by at most `step` per integration step
// (obstacles stay); the clock advances by the largest actual displacement.
struct Trajectory {
  World w;
  std::vector<double> dir;  // na x dim, |dir| <= 1
  double clock = 0.0;
  void Advance(double step) {
    double largest = 0.0;
    for (int i = 0; i < w.na; ++i) {
      double d2 = 0.0;
      for (int a = 0; a < w.dim; ++a) {
        double& x = w.pts[static_cast<size_t>(i) * w.dim + a];
        const double old = x;
        x += step * dir[static_cast<size_t>(i) * w.dim + a];
        d2 += (x - old) * (x - old);
      }
      largest = std::max(largest, std::sqrt(d2));
    }
    clock += largest;
  }
};

}  // namespace

TEST_CASE("RPRF certificates carried along trajectories keep every answer bitwise", "[culling]") {
  std::mt19937_64 rng(6161);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> g(0.0, 1.0);
  Tally total;
  for (const int dim : {2, 3}) {
    for (const int bi : {0, 2, 4}) {
      const BarrierParams& b = kBarriers[bi].b;
      for (const double near_radius : {0.0, 1.5 * b.D_s}) {
        auto f = Make(RprfParams(b, dim == 2 ? kShapes2d[bi % 5] : kShapes3d[bi % 3], dim), dim);
        Trajectory tr;
        tr.w = MakeWorld(rng, dim, 70, 4, Layout::kCrowdAndStragglers, b.D_s);
        // Unit directions; a third head for the crowd's centroid (closing in).
        tr.dir.assign(static_cast<size_t>(tr.w.na) * dim, 0.0);
        for (int i = 0; i < tr.w.na; ++i) {
          double n2 = 0.0;
          for (int a = 0; a < dim; ++a) {
            const double v = tr.w.vc[static_cast<size_t>(i) * dim + a];
            tr.dir[static_cast<size_t>(i) * dim + a] = u(rng) < 0.33 ? v : g(rng);
            n2 +=
                tr.dir[static_cast<size_t>(i) * dim + a] * tr.dir[static_cast<size_t>(i) * dim + a];
          }
          const double scale = n2 > 0.0 ? (u(rng) < 0.5 ? 1.0 : u(rng)) / std::sqrt(n2) : 0.0;
          for (int a = 0; a < dim; ++a) tr.dir[static_cast<size_t>(i) * dim + a] *= scale;
        }
        Rig rig(*f, near_radius, tr.w.na, tr.w.no);
        const double rho = rig.exact.rho();
        const int n_p = static_cast<int>(f->basis().rows.rows());
        std::vector<CullingCertificate> certs(tr.w.na, CullingCertificate(n_p));
        std::vector<FilterState> states(tr.w.na);
        // Step lengths in units of rho: none (the clock stands still), small
        // (a certificate serves several steps), up to the lifetime, beyond it.
        const double steps[] = {0.0,  0.05, 0.1,  0.2, 0.0,  0.35, 0.5,  0.05,
                                0.7,  1.5,  0.1,  0.1, 0.25, 0.0,  0.45, 0.5,
                                0.02, 0.02, 0.02, 0.3, 2.0,  0.1,  0.15, 0.05};
        for (size_t s = 0; s < sizeof(steps) / sizeof(steps[0]); ++s) {
          for (FilterState& st : states) {
            if (st.braked) st.Reset();  // keep the agents filtering
          }
          std::ostringstream what;
          what << Label(*f) << " [" << kBarriers[bi].name << "], R = " << rig.exact.near_radius()
               << ", rho = " << rho << ", step " << s << ", clock " << tr.clock;
          Tally t;
          CompareSnapshot(&rig, tr.w, &states, &t, what.str(), Memory::kCarried, 1, &certs,
                          tr.clock);
          total.Add(t);
          tr.Advance(steps[s] * rho);
        }
      }
    }
  }
  WARN("RPRF with certificates: " << total.Summary());
  CHECK(total.live_certificates > 0);
}

TEST_CASE("Near-set caches carried along trajectories keep every answer (RP, RPRF)", "[culling]") {
  // Steps in units of the skin: the cache serves while the clock advanced by
  // at most skin / 2 since it was filled and is refilled beyond; every near
  // set must be the radius query's and every answer the unculled one's.
  std::mt19937_64 rng(7272);
  std::normal_distribution<double> g(0.0, 1.0);
  Tally total;
  long refills = 0, served = 0;
  for (const FilterType type : {FilterType::kRp, FilterType::kRprf}) {
    for (const int dim : {2, 3}) {
      const BarrierParams& b = kBarriers[0].b;
      FilterParams fp = Params(type, b);
      if (type == FilterType::kRprf)
        fp = RprfParams(b, dim == 2 ? kShapes2d[0] : kShapes3d[0], dim);
      auto f = Make(fp, dim);
      Trajectory tr;
      tr.w = MakeWorld(rng, dim, 60, 3, Layout::kCrowdAndStragglers, b.D_s);
      tr.dir.resize(static_cast<size_t>(tr.w.na) * dim);
      for (double& v : tr.dir) v = g(rng) / std::sqrt(static_cast<double>(dim));
      Rig rig(*f, 0.0, tr.w.na, tr.w.no);
      const double skin = rig.exact.near_skin();
      REQUIRE(skin > 0.0);
      std::vector<NearCache> caches(tr.w.na);
      std::vector<FilterState> states(tr.w.na);
      const double steps[] = {0.0, 0.1, 0.3, 0.05, 0.6, 0.2, 0.2, 0.04, 1.5, 0.0, 0.45, 0.1};
      for (size_t s = 0; s < sizeof(steps) / sizeof(steps[0]); ++s) {
        for (FilterState& st : states) {
          if (st.braked) st.Reset();
        }
        std::vector<double> filled(tr.w.na);
        for (int i = 0; i < tr.w.na; ++i) filled[i] = caches[i].valid ? caches[i].clock : -1.0;
        std::ostringstream what;
        what << Label(*f) << ", skin " << skin << ", step " << s << ", clock " << tr.clock;
        Tally t;
        CompareSnapshot(&rig, tr.w, &states, &t, what.str(), Memory::kCarried, 1, nullptr, tr.clock,
                        &caches);
        total.Add(t);
        for (int i = 0; i < tr.w.na; ++i) {
          if (states[i].braked) continue;
          const bool live = filled[i] >= 0.0 && 2.0 * (tr.clock - filled[i]) <= skin;
          // A live cache is used as it is; a stale one is filled now.
          CHECK(caches[i].clock == (live ? filled[i] : tr.clock));
          ++(live ? served : refills);
        }
        tr.Advance(steps[s] * skin);
      }
    }
  }
  WARN("near caches: " << served << " served, " << refills << " filled; " << total.Summary());
  CHECK(served > 100);
  CHECK(refills > 100);
}

namespace {

// phi_kj of filter f as a function of the offset e = x_j - p_i (SPEC formulas).
double PhiOfOffset(const SafetyFilter& f, int k, const double* e) {
  const int n = f.dim();
  const FilterParams& fp = f.params();
  double r2 = 0.0;
  for (int a = 0; a < n; ++a) r2 += e[a] * e[a];
  const double r = std::sqrt(r2);
  double K = 0.0;
  for (int a = 0; a < n; ++a) K += f.basis().rows(k, a) * e[a] / r;
  return RefPhi(K, RefOffset(fp.barrier, r) / fp.delta, f.basis().c_A, fp.c_K, fp.c_P / fp.delta);
}

// A lower estimate of sup { phi_k(e') : |e' - e| <= D } by projected gradient
// ascent (central differences) from several starts; *arg receives e' - e.
double SupOverBall(const SafetyFilter& f, int k, const double* e, double D, std::mt19937_64& rng,
                   double* arg) {
  const int n = f.dim();
  std::normal_distribution<double> g(0.0, 1.0);
  double best = -kInf;
  double r = 0.0;
  for (int a = 0; a < n; ++a) r += e[a] * e[a];
  r = std::sqrt(r);
  std::vector<std::array<double, 3>> starts;
  starts.push_back({0.0, 0.0, 0.0});
  std::array<double, 3> inward{0.0, 0.0, 0.0};
  for (int a = 0; a < n; ++a) inward[a] = -e[a] / r * D;
  starts.push_back(inward);
  for (int s = 0; s < 4; ++s) {
    std::array<double, 3> d{0.0, 0.0, 0.0};
    double dn = 0.0;
    for (int a = 0; a < n; ++a) {
      d[a] = g(rng);
      dn += d[a] * d[a];
    }
    for (int a = 0; a < n; ++a) d[a] *= D / std::sqrt(dn);
    starts.push_back(d);
  }
  for (std::array<double, 3> d : starts) {
    double step = 0.5 * D;
    for (int it = 0; it < 30; ++it) {
      double x[3], grad[3], gn = 0.0;
      const double h = 1e-7 * std::max(r, 1.0);
      for (int a = 0; a < n; ++a) x[a] = e[a] + d[a];
      const double v = PhiOfOffset(f, k, x);
      if (v > best) {
        best = v;
        for (int a = 0; a < n; ++a) arg[a] = d[a];
      }
      for (int a = 0; a < n; ++a) {
        double xp[3], xm[3];
        for (int c = 0; c < n; ++c) xp[c] = xm[c] = x[c];
        xp[a] += h;
        xm[a] -= h;
        grad[a] = (PhiOfOffset(f, k, xp) - PhiOfOffset(f, k, xm)) / (2.0 * h);
        gn += grad[a] * grad[a];
      }
      if (!(gn > 0.0)) break;
      double dn = 0.0;
      for (int a = 0; a < n; ++a) {
        d[a] += step * grad[a] / std::sqrt(gn);
        dn += d[a] * d[a];
      }
      if (dn > D * D) {
        for (int a = 0; a < n; ++a) d[a] *= D / std::sqrt(dn);
      }
      step *= 0.8;
    }
  }
  return best;
}

struct Danger {
  double excess = -kInf;  // sup over the lifetime - bound[k]
  int i = -1, j = -1;
  double move[3] = {0.0, 0.0, 0.0};  // relative offset change realising it
};

// White-box check of a certificate just issued for agent i: every neighbour j
// left out of it (not kept, and not within R - rho, which keeps it within R
// while both agents move rho / 2) stays at or below bound[k] for every
// relative displacement up to rho. Records the pair closest to breaking it.
void CheckCertificate(const SafetyFilter& f, const NeighborCuller& culler, const World& w, int i,
                      const CullingCertificate& cert, std::mt19937_64& rng, Danger* danger,
                      long* pairs) {
  const int n = w.dim;
  const int n_p = static_cast<int>(f.basis().rows.rows());
  const double R = culler.near_radius(), rho = cert.rho;
  REQUIRE(rho >= culler.rho());
  REQUIRE(rho <= culler.max_rho());
  const double cp = f.params().c_P / f.params().delta;
  for (int j = 0; j < w.num(); ++j) {
    if (j == i) continue;
    if (std::find(cert.keep.begin(), cert.keep.end(), j) != cert.keep.end()) continue;
    double e[3], r2 = 0.0;
    for (int a = 0; a < n; ++a) {
      e[a] = w.p(j)[a] - w.p(i)[a];
      r2 += e[a] * e[a];
    }
    if (std::sqrt(r2) <= R - rho) continue;  // within R for the lifetime
    for (int k = 0; k < n_p; ++k) {
      if (!std::isfinite(cert.bound[k])) continue;
      // Cheap filter: a crude bound on the gain (4x PhiLipschitz) first.
      const double now = PhiOfOffset(f, k, e);
      if (now + 4.0 * rho * culler.PhiLipschitz(std::sqrt(r2) - rho) < cert.bound[k]) continue;
      ++*pairs;
      double arg[3] = {0.0, 0.0, 0.0};
      const double sup = SupOverBall(f, k, e, rho, rng, arg);
      const double tol = 1e-12 * (std::fabs(cert.bound[k]) + cp);
      if (sup - cert.bound[k] > danger->excess) {
        danger->excess = sup - cert.bound[k];
        danger->i = i;
        danger->j = j;
        for (int a = 0; a < n; ++a) danger->move[a] = arg[a];
      }
      if (!(sup <= cert.bound[k] + tol)) {
        FAIL(std::setprecision(17)
             << "agent " << i << ": neighbour " << j << " (|e| = " << std::sqrt(r2) << ", R = " << R
             << ", rho = " << rho << ") left out of the certificate reaches phi_" << k << " = "
             << sup << " > bound " << cert.bound[k] << " (now " << now
             << ") within a relative move of rho");
      }
    }
  }
}

}  // namespace

TEST_CASE("RPRF certificates: no neighbour left out can overtake a row bound within the lifetime",
          "[culling]") {
  std::mt19937_64 rng(7272);
  long certificates = 0, pairs = 0, adversarial_moves = 0;
  Tally total;
  for (const int dim : {2, 3}) {
    for (const int bi : {0, 2, 4}) {
      const BarrierParams& b = kBarriers[bi].b;
      for (const double near_radius : {0.0, 1.5 * b.D_s}) {
        for (int world = 0; world < 2; ++world) {
          auto f = Make(
              RprfParams(b, dim == 2 ? kShapes2d[(bi + world) % 5] : kShapes3d[(bi + world) % 3],
                         dim),
              dim);
          World w = MakeWorld(rng, dim, 60, 3,
                              world == 0 ? Layout::kCrowdAndStragglers : Layout::kUniform, b.D_s);
          Rig rig(*f, near_radius, w.na, w.no);
          const double rho = rig.exact.rho();
          const int n_p = static_cast<int>(f->basis().rows.rows());
          std::vector<CullingCertificate> certs(w.na, CullingCertificate(n_p));
          std::vector<FilterState> states(w.na);
          double clock = 0.0;
          std::ostringstream what;
          what << Label(*f) << " [" << kBarriers[bi].name << "], R = " << rig.exact.near_radius()
               << ", rho = " << rho << ", world " << world;
          Tally t;
          CompareSnapshot(&rig, w, &states, &t, what.str() + ", issue", Memory::kCarried, 1, &certs,
                          clock);
          Danger danger;
          for (int i = 0; i < w.na; ++i) {
            if (!certs[i].valid) continue;
            ++certificates;
            INFO(what.str() << ", agent " << i);
            CheckCertificate(*f, rig.exact, w, i, certs[i], rng, &danger, &pairs);
          }
          // The adversary: the pair closest to overtaking moves that way, each
          // agent by half of the relative move (the clock advances by that
          // half): first within the lifetime, then beyond it (the certificate
          // must then be renewed, not trusted).
          for (const double scale : {1.0, 2.0}) {
            if (danger.i < 0) break;
            for (FilterState& st : states) {
              if (st.braked) st.Reset();
            }
            double largest = 0.0;
            for (const int who : {danger.i, danger.j}) {
              if (who >= w.na) continue;  // obstacles stay
              const double sign = who == danger.j ? 0.5 : -0.5;
              double d2 = 0.0;
              for (int a = 0; a < dim; ++a) {
                double& x = w.pts[static_cast<size_t>(who) * dim + a];
                const double old = x;
                x += sign * scale * danger.move[a];
                d2 += (x - old) * (x - old);
              }
              largest = std::max(largest, std::sqrt(d2));
            }
            clock += largest;
            ++adversarial_moves;
            CompareSnapshot(&rig, w, &states, &t, what.str() + ", after the adversarial move",
                            Memory::kCarried, 1, &certs, clock);
          }
          total.Add(t);
        }
      }
    }
  }
  WARN("certificates checked " << certificates << ", (neighbour, row) pairs examined " << pairs
                               << ", adversarial moves " << adversarial_moves << "\n  "
                               << total.Summary());
  CHECK(certificates > 0);
  CHECK(pairs > 0);
}

TEST_CASE(
    "RPRF certificate lifetime follows the displacement clock (2 x advance <= rho), rho its rate",
    "[culling]") {
  // Same positions throughout: a certificate just issued certifies every row
  // it covers while the clock has advanced by <= rho / 2 (no search: no
  // fallback counted) and must be renewed (a search: one fallback) beyond.
  std::mt19937_64 rng(9393);
  long probed = 0, grown_probed = 0;
  for (const int dim : {2, 3}) {
    const BarrierParams& b = kBarriers[0].b;
    auto f = Make(RprfParams(b, dim == 2 ? kShapes2d[0] : kShapes3d[0], dim), dim);
    const World w = MakeWorld(rng, dim, 80, 3, Layout::kCrowdAndStragglers, b.D_s);
    Rig rig(*f, 0.0, w.na, w.no);
    const double rho = rig.exact.rho();
    const int n_p = static_cast<int>(f->basis().rows.rows());
    KdTree tree;
    tree.Build(w.pts.data(), w.num(), dim);
    for (int i = 0; i < w.na; ++i) {
      INFO(Label(*f) << ", rho = " << rho << "\n" << DescribeAgent(w, i));
      const double* vc = &w.vc[static_cast<size_t>(i) * dim];
      CullingCertificate cert(n_p);
      std::vector<int> memory(rig.exact.memory_size(), -1);
      FilterResult ref;
      FilterState s_ref;
      CullingStats none_stats;
      rig.none.Evaluate(i, tree, w.pts.data(), vc, &s_ref, nullptr, &rig.ws, &rig.scratch, &ref,
                        &none_stats);
      auto evaluate = [&](double clock) {
        CullingStats stats;
        FilterState s;
        FilterResult r;
        rig.exact.Evaluate(i, tree, w.pts.data(), vc, &s, memory.data(), &rig.ws, &rig.scratch, &r,
                           &stats, &cert, clock);
        REQUIRE(r.status == ref.status);
        for (int a = 0; a < dim; ++a) REQUIRE(r.v_star[a] == ref.v_star[a]);
        REQUIRE(r.d == ref.d);
        return stats.fallbacks;
      };
      const double c0 = 10.0;
      if (evaluate(c0) != 1 || !cert.valid) continue;  // no certificate issued
      REQUIRE(cert.clock == c0);
      ++probed;
      CHECK(evaluate(c0 + 0.49 * rho) == 0);  // live: trusted
      CHECK(cert.clock == c0);
      CHECK(evaluate(c0 + 0.51 * rho) == 1);  // stale: renewed
      CHECK(cert.clock == c0 + 0.51 * rho);
      // Issued after a small step: the smallest lifetime.
      CHECK(cert.rho == rho);
      // The clock's rate sets the next certificate's lifetime: after a step of
      // rho (stale, renewed) it lives 2 kCertificateLife rho, capped at max_rho.
      const double c1 = c0 + 1.51 * rho;
      CHECK(evaluate(c1) == 1);
      if (!cert.valid) continue;  // this one was not issued (too many kept)
      const double grown = rig.exact.CertificateRho(rho);
      CHECK(grown == std::min(rig.exact.max_rho(), 2.0 * safeqp::kCertificateLife * rho));
      CHECK(cert.rho == grown);
      CHECK(evaluate(c1 + 0.49 * grown) == 0);  // live for longer
      CHECK(evaluate(c1 + 0.51 * grown) == 1);  // and no longer
      ++grown_probed;
    }
  }
  CHECK(probed > 10);
  CHECK(grown_probed > 10);
}
