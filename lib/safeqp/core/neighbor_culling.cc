#include "safeqp/core/neighbor_culling.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace safeqp {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// Margin covering the rounding of phi and of its bounds (file comment).
constexpr double kPhiMargin = 1e-12;

// pt = p - x and |pt|^2, in the operation order of SafetyFilter::Geometry, so
// the culled rows and phi_kj are the bits the filter computes.
inline double Relative(const double* p, const double* x, int n, double* pt) {
  double d2 = 0.0;
  for (int a = 0; a < n; ++a) {
    pt[a] = p[a] - x[a];
    d2 += pt[a] * pt[a];
  }
  return d2;
}

// phat = pt / dist (Geometry's order) and K = A^r_k^T (-phat).
inline void Unit(const double* pt, double dist, int n, double* ph) {
  const double inv = 1.0 / dist;
  for (int a = 0; a < n; ++a) ph[a] = pt[a] * inv;
}
inline double RowK(const double* ak, const double* ph, int n) {
  double K = 0.0;
  for (int a = 0; a < n; ++a) K -= ak[a] * ph[a];
  return K;
}

// Appends the n entries at x to v (capacity reserved: no reallocation).
inline void Append(const double* x, int n, std::vector<double>* v) {
  for (int a = 0; a < n; ++a) v->push_back(x[a]);
}

}  // namespace

const char* ToString(CullingConfig::Mode m) { return EnumToString(CullingModeNames(), m); }

Problems CullingConfig::Validate(double D_s) const {
  Problems out;
  if (!std::isfinite(near_radius) || near_radius < 0 || (near_radius > 0 && !(near_radius > D_s))) {
    out.push_back(
        {"near_radius", "must be 0 (automatic) or a number > D_s = " + ProblemNumber(D_s) +
                            " m (got " + ProblemNumber(near_radius) + ")"});
  }
  return out;
}

double CullingConfig::Radius(const BarrierParams& b) const {
  return near_radius > 0 ? near_radius : std::max(3.0 * b.D_s, 4.0 * b.D);
}

CullingScratch::CullingScratch(int num_points, int dim, int basis_rows) {
  ids.reserve(num_points);
  coords.reserve(static_cast<size_t>(num_points) * dim);
  stamp.assign(num_points, 0u);
  best.assign(std::max(basis_rows, 0), 0.0);
  argmax.assign(std::max(basis_rows, 0), -1);
  target.assign(std::max(basis_rows, 0), 0.0);
  sigma.assign(std::max(basis_rows, 0), 0.0);
  kept.assign(num_points, 0u);
  rowmask.reserve(num_points);
  slot.assign(num_points, 0);
  row_bits.assign(std::max(basis_rows, 0), ~std::uint64_t{0});  // every row (k >= 64)
  for (int k = 0; k < basis_rows && k < 64; ++k) row_bits[k] = std::uint64_t{1} << k;
  violated.reserve(num_points);
  open.reserve(std::max(basis_rows, 0));
  // KdTree::PoolSize: median splits give a height of at most log2(num) + 2.
  int levels = 3;
  while ((1 << (levels - 3)) < num_points && levels < 40) ++levels;
  row_pool.assign(static_cast<size_t>(levels + 2) * std::max(basis_rows, 0), 0);
}

NeighborCuller::NeighborCuller(const SafetyFilter& filter, const CullingConfig& config,
                               int num_agents, int num_obstacles)
    : filter_(filter), config_(config), na_(num_agents), no_(num_obstacles), dim_(filter.dim()) {
  const BarrierParams& b = filter.params().barrier;
  radius_ = config.Radius(b);
  radius2_ = radius_ * radius_;
  skin_ = 0.25 * radius_;
  if (filter.params().type == FilterType::kRprf) {
    const double delta = filter.params().delta;
    const double mu0 = 1.0 / b.D_s;
    // Culled neighbours: a in (alpha_V(-mu_0), O(R)] / delta.
    phi_bar_ = PhiUpperBound(-1.0, 1.0, b.Alpha(-mu0) / delta, b.Offset(radius_) / delta);
    phi_neg_ = PhiUpperBound(-1.0, 0.0, b.Alpha(-mu0) / delta, b.Alpha(-mu0) / delta);
    memory_size_ = static_cast<int>(filter.basis().rows.rows());
    c_A_ = filter.basis().c_A;
    c_K_ = filter.params().c_K;
    cp_ = filter.params().c_P / delta;
    // Certificates: agents may move rho / 2 before one is renewed (R - 2 rho > D_s).
    // The factor was tuned by instruction counts on a 1000-agent ring and crossing:
    // a longer life keeps more neighbours in S than it saves searches.
    rho_ = 0.0025 * (radius_ - b.D_s);
    rho_max_ = 0.01 * (radius_ - b.D_s);
    // |d phi / d K| <= |a| (1 + c_K) + c_K c_P / delta with |a| < |alpha_V(-mu_0)| / delta.
    phi_dk_ = std::fabs(b.Alpha(-mu0)) / delta * (1.0 + c_K_) + c_K_ * cp_;
    alpha_slope_ =
        b.alpha == AlphaFamily::kCubic ? b.alpha_c + 3.0 * b.alpha_c3 * mu0 * mu0 : b.alpha_c;
  }
}

namespace {

// Supremum (kUpper) or infimum of phi over [K_lo, K_hi] x [a_lo, a_hi]: phi is
// affine in a and, for fixed a, continuous and piecewise in K (constant below
// c_A - 1 / c_K, quadratic up to c_A, linear above), so the extremum is among
// the interval's ends, the breakpoints inside it and the quadratic's vertex
// when it bends that way (concave, a < 0, for the supremum; convex, a > 0,
// for the infimum).
template <bool kUpper>
double PhiExtremum(double K_lo, double K_hi, double a_lo, double a_hi, double c_A, double c_K,
                   double cp) {
  const double k1 = c_A - 1.0 / c_K;  // below: sat = 1
  double best = kUpper ? -kInf : kInf;
  for (const double a : {a_lo, a_hi}) {
    auto eval = [&](double K) {
      const double phi = ReshapingTerm(K, a, c_A, c_K, cp);
      best = kUpper ? std::max(best, phi) : std::min(best, phi);
    };
    eval(K_lo);
    eval(K_hi);
    if (c_A > K_lo && c_A < K_hi) eval(c_A);
    if (k1 > K_lo && k1 < K_hi) eval(k1);
    if (kUpper ? a < 0.0 : a > 0.0) {
      // Vertex of the quadratic piece on (max(K_lo, k1), min(K_hi, c_A)).
      const double kv = -(a - c_K * c_A * a + c_K * cp) / (2.0 * c_K * a);
      if (kv > std::max(K_lo, k1) && kv < std::min(K_hi, c_A)) eval(kv);
    }
  }
  return best;
}

}  // namespace

double NeighborCuller::PhiUpperBound(double K_lo, double K_hi, double a_lo, double a_hi) const {
  // The filter's own parameters: the constructor calls this before c_A_, c_K_, cp_ are set.
  const FilterParams& fp = filter_.params();
  return PhiExtremum<true>(K_lo, K_hi, a_lo, a_hi, filter_.basis().c_A, fp.c_K, fp.c_P / fp.delta);
}

double NeighborCuller::PhiLowerBound(double K_lo, double K_hi, double a_lo, double a_hi) const {
  return PhiExtremum<false>(K_lo, K_hi, a_lo, a_hi, c_A_, c_K_, cp_);
}

void NeighborCuller::Evaluate(int i, const KdTree& tree, const double* all, const double* v_c,
                              FilterState* state, int* memory, FilterWorkspace* ws,
                              CullingScratch* scratch, FilterResult* out, CullingStats* stats,
                              CullingCertificate* cert, double clock, const int* hint,
                              NearCache* near_cache) const {
  ++stats->evaluations;
  scratch->near_known = false;
  if (config_.mode == CullingConfig::Mode::kNone) {
    EvaluateAll(i, all, v_c, state, ws, scratch, out);
    stats->rows += na_ - 1 + no_;
    return;
  }
  if (++scratch->epoch == 0) {  // wrapped: clear the stamps once
    std::fill(scratch->stamp.begin(), scratch->stamp.end(), 0u);
    std::fill(scratch->kept.begin(), scratch->kept.end(), 0u);
    scratch->epoch = 1;
  }
  if (filter_.params().type == FilterType::kRprf) {
    EvaluateRprf(i, tree, all, v_c, state, memory, cert, near_cache, clock, hint, ws, scratch, out,
                 stats);
  } else {
    EvaluateQp(i, tree, all, v_c, state, memory, near_cache, clock, ws, scratch, out, stats);
  }
}

void NeighborCuller::NearSet(int i, const KdTree& tree, const double* all, NearCache* cache,
                             double clock, CullingScratch* s) const {
  const int n = dim_;
  const double* p = all + static_cast<size_t>(i) * n;
  s->ids.clear();
  if (cache == nullptr) {
    tree.RadiusQuery(p, radius2_, i, &s->ids);
    return;
  }
  if (!cache->valid || 2.0 * (clock - cache->clock) > skin_) {
    cache->ids.clear();
    const double outer = radius_ + skin_;
    tree.RadiusQuery(p, outer * outer, i, &cache->ids);
    cache->clock = clock;
    cache->valid = true;
  }
  for (const int id : cache->ids) {
    const double* x = all + static_cast<size_t>(id) * n;
    double d2 = 0.0;  // as the radius query computes it
    for (int a = 0; a < n; ++a) d2 += (x[a] - p[a]) * (x[a] - p[a]);
    if (d2 <= radius2_) s->ids.push_back(id);
  }
}

void NeighborCuller::EvaluateAll(int i, const double* all, const double* v_c, FilterState* state,
                                 FilterWorkspace* ws, CullingScratch* s, FilterResult* out) const {
  const int n = dim_;
  s->coords.clear();
  for (int id = 0; id < na_ + no_; ++id) {
    if (id == i) continue;
    Append(all + id * n, n, &s->coords);
  }
  filter_.Evaluate(all + i * n, s->coords.data(), na_ - 1 + no_, v_c, state, ws, out);
}

namespace {

// Gathers the positions of s->ids into s->coords.
void Gather(const double* all, int n, CullingScratch* s) {
  s->coords.clear();
  for (int id : s->ids) Append(all + id * n, n, &s->coords);
}

constexpr std::uint64_t kAllRows = ~std::uint64_t{0};

// Adds id to S, evaluated on the rows of `mask`.
void AddToSet(int id, const double* x, int n, CullingScratch* s, std::uint64_t mask = kAllRows) {
  s->stamp[id] = s->epoch;
  s->slot[id] = static_cast<int>(s->ids.size());
  s->ids.push_back(id);
  s->rowmask.push_back(mask);
  Append(x, n, &s->coords);
}

// S := the near set (ids already in s->ids), every row.
void StartSet(const double* all, int n, CullingScratch* s) {
  s->rowmask.assign(s->ids.size(), kAllRows);
  for (int q = 0; q < static_cast<int>(s->ids.size()); ++q) {
    s->stamp[s->ids[q]] = s->epoch;
    s->slot[s->ids[q]] = q;
  }
  Gather(all, n, s);
}

// Records the nearest point of the near set (the first `near` entries of S)
// to q (CullingScratch::near_nearest).
void NoteNearest(const double* q, int near, int n, CullingScratch* s) {
  int best = -1;
  double best2 = 0.0;
  for (int k = 0; k < near; ++k) {
    const double* x = &s->coords[static_cast<size_t>(k) * n];
    double d2 = 0.0;
    for (int a = 0; a < n; ++a) d2 += (x[a] - q[a]) * (x[a] - q[a]);
    if (best < 0 || d2 < best2) {  // ids ascend: ties keep the smallest id
      best = s->ids[k];
      best2 = d2;
    }
  }
  s->near_known = true;
  s->near_nearest = best;
  s->near_nearest_d2 = best2;
}

// Conventional / RP: finds the culled rows the solution u violates.
struct QpCertifier {
  const KdTree& tree;
  const BarrierParams& barrier;
  const double* p;
  const double* v;   // v*
  double w;          // d / delta (RP) or 1 (conventional)
  double d;          // d (RP) or 0 (conventional)
  double inv_scale;  // 1 / delta (RP) or 1
  double xs;         // solver's scale max(1, |q|_inf, |x|_inf)
  bool rp;
  double speed;
  double R, R2;
  CullingScratch* s;
  int n;

  bool Visit(const KdTree::Node& nd) const {
    const double far2 = tree.BoxFarDistance2(nd, p);
    if (far2 <= R2) return false;  // every point is in the near set
    const double r_lo = std::max(std::sqrt(tree.BoxDistance2(nd, p)), R);
    const double r_hi = std::sqrt(far2);
    double c = 0.0;
    for (int a = 0; a < n; ++a) c += std::max(v[a] * (nd.lo[a] - p[a]), v[a] * (nd.hi[a] - p[a]));
    const double t1 = c > 0.0 ? std::min(speed, c / r_lo) : c / r_hi;
    return t1 + barrier.Offset(r_lo) * w > 0.0;
  }
  void Point(int slot) {
    const int id = tree.Id(slot);
    if (s->stamp[id] == s->epoch) return;
    const double* x = tree.Point(slot);
    // The row as Geometry builds it, tested as the solver tests it.
    double pt[kMaxDim];
    const double dist = std::sqrt(Relative(p, x, n, pt));
    const double inv = 1.0 / dist;
    const double as = barrier.Offset(dist) * inv_scale;
    double gx = 0.0, g2 = 0.0;
    for (int a = 0; a < n; ++a) {
      const double g = -pt[a] * inv;
      gx += g * v[a];
      g2 += g * g;
    }
    double h = 0.0;
    if (rp) {
      gx += as * d;
      g2 += as * as;
    } else {
      h = -as;
    }
    const double excess = gx - h - kFeasibilityTol * (std::sqrt(g2) * xs + std::fabs(h));
    if (excess > 0.0) s->violated.emplace_back(-excess / std::sqrt(g2), id);
  }
};

// RPRF: raises the running maxima of a^r_k over the open rows with culled
// neighbours (argmax tracked). With a certificate (rho > 0) it also collects
// the neighbours that could come within reach of the row maxima while every
// agent moves by at most rho / 2 (file comment, "Certificates").
struct RprfCertifier {
  const KdTree& tree;
  const NeighborCuller& culler;
  const BarrierParams& barrier;
  const double* rows;  // A^r, n_p x n
  double c_A, c_K, cp, inv_scale;
  const double* p;
  double R, R2;  // region: r > R
  double rho;    // 0: this evaluation only
  CullingCertificate* cert;
  CullingScratch* s;
  const double* all;  // every point by id (the tree's source array)
  int n;
  bool overflow = false;
  bool pruned_full = false;  // a prune of the full keep list freed little

  // Writes the rows of `open` the node cannot prune to `still_open`. A row
  // whose running maximiser the node holds stays open untested: the node's
  // bound is at least that point's phi, which is at least the row's target
  // (T_k <= best_k). Keeping a row open never loses exactness; it only spares
  // the bound on the path to each maximiser.
  int Visit(const KdTree::Node& nd, const int* open, int n_open, int* still_open) const {
    int n_test = 0;
    for (int q = 0; q < n_open; ++q) {
      if (!Holds(nd, open[q])) still_open[n_test++] = open[q];
    }
    int count = n == 2 ? Visit2(nd, still_open, n_test, still_open)
                       : VisitBox(nd, still_open, n_test, still_open);
    if (count < 0) return 0;  // every point of the node is near
    for (int q = 0; q < n_open && count < n_open; ++q) {
      if (Holds(nd, open[q])) still_open[count++] = open[q];
    }
    return count;
  }
  // Whether the node holds row k's running maximiser.
  bool Holds(const KdTree::Node& nd, int k) const {
    const int id = s->argmax[k];
    if (id < 0) return false;
    const int slot = tree.SlotOf(id);
    return slot >= nd.begin && slot < nd.end;
  }

  // The a range of a node's points (r in [r_lo, r_hi]) and what the row
  // bounds need of it.
  struct Ranges {
    double a_lo, a_hi, peak_lo, peak_hi, dK;
    bool negative;
  };
  // With a certificate (rho > 0) the ranges cover the points' values over the
  // lifetime: a relative move of at most rho keeps r in [r_lo - rho, r_hi + rho]
  // and changes K by at most rho / (r_lo - rho) (|grad K| <= 1 / r).
  Ranges MakeRanges(double r_lo, double r_hi) const {
    Ranges g;
    NearRanges(r_lo, &g);
    FarRanges(r_lo, r_hi, &g);
    return g;
  }
  // The part of the ranges that depends on r_lo only (a_hi, peak_hi, negative).
  void NearRanges(double r_lo, Ranges* g) const {
    g->a_hi = barrier.Offset(r_lo - rho) * inv_scale;
    // r - rho > R - 2 rho > D_s: every culled a is negative (the fast bound's premise).
    g->negative = g->a_hi < 0.0;
    g->peak_hi = g->negative ? culler.PhiPeak(g->a_hi) : 0.0;
  }
  // The rest (after NearRanges of the same r_lo).
  void FarRanges(double r_lo, double r_hi, Ranges* g) const {
    g->a_lo = barrier.Offset(r_hi + rho) * inv_scale;
    g->peak_lo = g->negative ? culler.PhiPeak(g->a_lo) : 0.0;
    g->dK = rho > 0.0 ? rho / (r_lo - rho) : 0.0;
  }
  // The distance test of a node whose points have r >= r_lo over the lifetime
  // (before any direction is computed): writes to `out` the rows of `open` that
  // may reach their target whatever the directions, and fills g's NearRanges.
  // For a < 0, phi grows with a where K >= 0 and falls where K < 0, so over
  // every direction and every a in (O_inf, a_hi] / delta
  //   phi <= max(sup_{K in [0, 1]} phi(K, a_hi), sup_{K in [-1, 0]} phi(K, O_inf / delta)),
  // the first term at the point of [0, 1] nearest to PhiPeak(a_hi), the second
  // a constant of the culler (NeighborCuller::phi_neg_bound). It bounds what Open
  // computes for any K range (up to rounding, which the margin covers), so a row
  // it closes Open closes too: the search visits the same nodes and points, only
  // without the corners of the far ones.
  int DistanceOpen(double r_lo, const int* open, int n_open, int* out, Ranges* g) const {
    NearRanges(r_lo, g);
    if (!g->negative) {
      if (out != open) std::copy(open, open + n_open, out);
      return n_open;
    }
    // K in [0, 1] at a_hi (K_lo = 0: PhiUpperBoundNegative's K < 0 part is not taken).
    const double sup =
        std::max(culler.PhiUpperBoundNegative(0.0, 1.0, g->a_hi, g->a_hi, g->peak_hi, g->peak_hi),
                 culler.phi_neg_bound());
    int count = 0;
    for (int q = 0; q < n_open; ++q) {
      const int k = open[q];
      const double target = s->target[k];
      if (sup + kPhiMargin * (std::fabs(target) + cp) > target) out[count++] = k;
    }
    return count;
  }
  // Whether row k may still reach its target over K in [K_lo, K_hi] (widened
  // by the lifetime's dK).
  bool Open(int k, double K_lo, double K_hi, const Ranges& g) const {
    const double target = s->target[k];
    K_lo = std::max(-1.0, K_lo - g.dK);
    K_hi = std::min(1.0, K_hi + g.dK);
    const double bound =
        g.negative ? culler.PhiUpperBoundNegative(K_lo, K_hi, g.a_lo, g.a_hi, g.peak_lo, g.peak_hi)
                   : culler.PhiUpperBound(K_lo, K_hi, g.a_lo, g.a_hi);
    return bound + kPhiMargin * (std::fabs(target) + cp) > target;
  }

  // Any dimension: the axis-aligned box lo/hi. `open` and `still_open` may be
  // the same array (compacted in place); -1: every point of the node is near.
  int VisitBox(const KdTree::Node& nd, const int* open, int n_open, int* still_open) const {
    const double far2 = tree.BoxFarDistance2(nd, p);
    if (far2 <= R2) return -1;
    if (n_open == 0) return 0;
    // The ball |x - c| <= rad around the box centre: every direction from p
    // to the node is within beta (sin beta = rad / D) of w = c - p.
    double w[kMaxDim], D2 = 0.0;
    for (int a = 0; a < n; ++a) {
      w[a] = nd.c[a] - p[a];
      D2 += w[a] * w[a];
    }
    const double D = std::sqrt(D2);
    const double r_lo = std::max(std::max(std::sqrt(tree.BoxDistance2(nd, p)), R), D - nd.rad);
    Ranges g;
    const int n_near = DistanceOpen(r_lo, open, n_open, still_open, &g);
    if (n_near == 0) return 0;
    const double r_hi = std::min(std::sqrt(far2), D + nd.rad);
    const bool cone = D > 2.0 * nd.rad;
    const double sb = cone ? nd.rad / D : 1.0, cb = std::sqrt(1.0 - sb * sb);
    const double invD = cone ? 1.0 / D : 0.0;
    FarRanges(r_lo, r_hi, &g);
    int count = 0;  // still_open is compacted in place (count <= q)
    for (int q = 0; q < n_near; ++q) {
      const int k = still_open[q];
      const double* ak = rows + k * n;
      double c = 0.0, e = 0.0;
      for (int a = 0; a < n; ++a) {
        const double u = ak[a] * (nd.lo[a] - p[a]), v = ak[a] * (nd.hi[a] - p[a]);
        c += std::max(u, v);
        e += std::min(u, v);
      }
      double K_hi = c > 0.0 ? std::min(1.0, c / r_lo) : c / r_hi;
      double K_lo = e < 0.0 ? std::max(-1.0, e / r_lo) : e / r_hi;
      if (cone) {  // K in [cos(theta + beta), cos(theta - beta)], theta = angle(A_k, w)
        double ct = 0.0;
        for (int a = 0; a < n; ++a) ct += ak[a] * w[a];
        ct *= invD;
        const double st = std::sqrt(std::max(0.0, 1.0 - ct * ct));
        if (ct < cb) K_hi = std::min(K_hi, ct * cb + st * sb + 1e-14);
        if (ct > -cb) K_lo = std::max(K_lo, ct * cb - st * sb - 1e-14);
      }
      if (Open(k, K_lo, K_hi, g)) still_open[count++] = k;
    }
    return count;
  }

  // 2-D: the node's oriented box (spatial_index.h), in its own frame with
  // origin c. The directions from p to a box that does not hold p form an
  // angle interval whose ends are corners, so K over the box lies between the
  // corners' K unless the line p + t A meets the box (t >= 0: K reaches 1;
  // t <= 0: -1). Every quantity is a difference from c or p, so rounding is
  // relative to the distances; K is widened past it (a wider bound only
  // prunes less).
  // `open` and `still_open` may be the same array; -1: every point is near.
  int Visit2(const KdTree::Node& nd, const int* open, int n_open, int* still_open) const {
    const double e0 = nd.e[0], e1 = nd.e[1];
    const double dx = p[0] - nd.c[0], dy = p[1] - nd.c[1];
    const double qx = dx * e0 + dy * e1, qy = -dx * e1 + dy * e0;  // p in the box frame
    double near2 = 0.0, far2 = 0.0;
    {
      const double q2[2] = {qx, qy};
      for (int a = 0; a < 2; ++a) {
        const double lo = nd.olo[a] - q2[a], hi = nd.ohi[a] - q2[a];
        const double g = lo > 0.0 ? lo : (hi < 0.0 ? -hi : 0.0);
        const double f = std::max(-lo, hi);
        near2 += g * g;
        far2 += f * f;
      }
    }
    if (far2 <= R2) return -1;
    if (!(near2 > 0.0)) {
      // p may be inside: no direction is excluded and r_lo = R, so the bound
      // is phi's supremum over nearly every culled value, while the open rows
      // are those phi_bar does not certify; such a row hardly ever closes here.
      // Every row stays open untested (never less exact; at most a visit more).
      if (still_open != open) std::copy(open, open + n_open, still_open);
      return n_open;
    }
    if (n_open == 0) return 0;
    const double r_lo = std::max(std::sqrt(near2), R);
    Ranges g;
    const int n_near = DistanceOpen(r_lo, open, n_open, still_open, &g);
    if (n_near == 0) return 0;
    const double r_hi = std::sqrt(far2);
    FarRanges(r_lo, r_hi, &g);
    int count = 0;  // still_open is compacted in place (count <= q)
    // The directions from p to the box (p outside it) form an angle interval
    // narrower than pi whose ends are two corners. p lies beyond the box along
    // an axis s of its frame (the one whose gap made near2 > 0); every corner
    // is then on one side (sigma s > 0, s relative to p) and its direction is
    // ordered by the slope t / (sigma s), t the other axis. The smallest slope
    // is on the edge t = tlo, at the near s when tlo < 0 and the far s when not;
    // the largest on t = thi, at the near s when thi > 0.
    const double q2[2] = {qx, qy};
    const int sa = (nd.olo[0] - qx > 0.0 || nd.ohi[0] - qx < 0.0) ? 0 : 1, ta = 1 - sa;
    const double slo = nd.olo[sa] - q2[sa], shi = nd.ohi[sa] - q2[sa];
    const bool ahead = slo > 0.0;  // the box lies toward +s
    const double s_near = ahead ? slo : shi, s_far = ahead ? shi : slo;
    const double tlo = nd.olo[ta] - q2[ta], thi = nd.ohi[ta] - q2[ta];
    double cu[2][2];  // unit vectors from p to the two end corners, world frame
    double closest = kInf;
    for (int c = 0; c < 2; ++c) {
      const double t = c == 0 ? tlo : thi;
      const double sc = (c == 0 ? tlo < 0.0 : thi > 0.0) ? s_near : s_far;
      const double x = sa == 0 ? sc : t, y = sa == 0 ? t : sc;  // box frame
      const double d = std::sqrt(x * x + y * y);
      closest = std::min(closest, d);
      const double inv = 1.0 / d;
      cu[c][0] = (x * e0 - y * e1) * inv;
      cu[c][1] = (x * e1 + y * e0) * inv;
    }
    if (!(closest > 0.0 && closest < kInf)) {  // a corner at p (or underflow): no exclusion
      for (int q = 0; q < n_near; ++q) {
        if (Open(still_open[q], -1.0, 1.0, g)) still_open[count++] = still_open[q];
      }
      return count;
    }
    // The rounding of a corner's direction is relative to |p - c| + extent
    // over that corner's distance; K is widened by a generous multiple of it.
    const double ext = std::max(nd.ohi[0] - nd.olo[0], nd.ohi[1] - nd.olo[1]);
    const double widen = 1e-14 * (1.0 + (std::fabs(qx) + std::fabs(qy) + ext) / closest);
    // A = a u_0 + b u_1 with a, b >= 0 (the line p + t A meets the box at some
    // t >= 0, K reaches 1) when both crosses below have the sign of
    // cross(u_0, u_1); with the opposite sign -A does (K reaches -1); otherwise
    // K over the box lies between the ends' values. cross(u_0, u_1) = 0 (a
    // box seen edge-on) takes both: K in [-1, 1].
    const double turn = cu[0][0] * cu[1][1] - cu[0][1] * cu[1][0];
    const double sgn = turn > 0.0 ? 1.0 : (turn < 0.0 ? -1.0 : 0.0);
    for (int q = 0; q < n_near; ++q) {
      const int k = still_open[q];
      const double* ak = rows + k * 2;
      const double k0 = ak[0] * cu[0][0] + ak[1] * cu[0][1];
      const double k1 = ak[0] * cu[1][0] + ak[1] * cu[1][1];
      const double c0 = sgn * (cu[0][0] * ak[1] - cu[0][1] * ak[0]);  // cross(u_0, A)
      const double c1 = sgn * (ak[0] * cu[1][1] - ak[1] * cu[1][0]);  // cross(A, u_1)
      const double K_hi = c0 >= 0.0 && c1 >= 0.0 ? 1.0 : std::min(1.0, std::max(k0, k1) + widen);
      const double K_lo = c0 <= 0.0 && c1 <= 0.0 ? -1.0 : std::max(-1.0, std::min(k0, k1) - widen);
      if (Open(k, K_lo, K_hi, g)) still_open[count++] = k;
    }
    return count;
  }
  // A row pruned at an ancestor box has phi_kj below its target over the
  // lifetime for every point of the box (targets only rise): it cannot raise
  // the row's maximum nor need the point kept, so only the leaf's open rows
  // are tested.
  void Point(int slot, const int* open, int n_open) {
    const int id = tree.Id(slot);
    if (cert == nullptr && s->stamp[id] == s->epoch) return;
    const double* x = tree.Point(slot);
    double pt[kMaxDim], ph[kMaxDim];
    const double d2 = Relative(p, x, n, pt);
    if (d2 <= R2) return;  // near for the certificate's lifetime
    const double dist = std::sqrt(d2);
    Unit(pt, dist, n, ph);
    const double as = barrier.Offset(dist) * inv_scale;
    // The point's values over the lifetime: the ranges of a node of r_lo =
    // r_hi = dist, made only when needed. Their supremum is at most phi +
    // Lambda(dist - rho) rho (PhiLipschitz): a point below its target by that
    // much is not kept without them.
    const double lip = rho > 0.0 ? culler.PhiLipschitz(dist - rho) * rho : 0.0;
    Ranges g{};
    bool ranged = false;
    auto ranges = [&]() -> const Ranges& {
      if (!ranged) g = MakeRanges(dist, dist);
      ranged = true;
      return g;
    };
    std::uint64_t keep = 0;  // rows the point is kept for (all rows when n_p > 64)
    for (int q = 0; q < n_open; ++q) {
      const int k = open[q];
      const double K = RowK(rows + k * n, ph, n);
      const double phi = ReshapingTerm(K, as, c_A, c_K, cp);
      if (phi > s->best[k]) {
        s->best[k] = phi;
        s->argmax[k] = id;
        // The target: this maximiser's own infimum over the lifetime (phi
        // itself without a certificate), never lowered (a node pruned against
        // an earlier target stays pruned).
        double low = phi;
        if (rho > 0.0) {
          const Ranges& r = ranges();
          low = culler.PhiLowerBound(std::max(-1.0, K - r.dK), std::min(1.0, K + r.dK), r.a_lo,
                                     r.a_hi);
        }
        s->target[k] = std::max(s->target[k], low);
      }
      if (rho > 0.0 && Reaches(k, K, phi, lip, ranges())) {
        keep |= k < 64 ? std::uint64_t{1} << k : kAllRows;
      }
    }
    if (cert != nullptr && keep != 0 && s->kept[id] != s->epoch) {
      // A full list is tested again once; when that frees little, the
      // second pass (EvaluateRprf) does better than pruning at every point.
      if (static_cast<int>(cert->keep.size()) >= kMaxKeep && !pruned_full) {
        Prune();
        pruned_full = static_cast<int>(cert->keep.size()) > kMaxKeep / 2;
      }
      if (static_cast<int>(cert->keep.size()) < kMaxKeep) {
        cert->keep.push_back(id);
        cert->keep_rows.push_back(keep);
        s->kept[id] = s->epoch;
      } else {
        overflow = true;
      }
    }
  }

  // The keep test: whether a point at K with phi (lip: its Lipschitz drift
  // over the lifetime, g: its lifetime ranges) may reach row k's target.
  bool Reaches(int k, double K, double phi, double lip, const Ranges& g) const {
    return phi + lip + kPhiMargin * (std::fabs(phi) + cp) > s->target[k] && Open(k, K, K, g);
  }

  // Tests the kept neighbours again against the current targets and drops
  // the rows (and the neighbours) that no longer reach them: a neighbour met
  // before its row's maximiser was kept against a lower target. Exact: a
  // dropped row fails the same test as every neighbour never kept, so U_k =
  // T_k bounds it over the lifetime. Computed as Point computes it.
  void Prune() {
    size_t w = 0;
    for (size_t q = 0; q < cert->keep.size(); ++q) {
      const int id = cert->keep[q];
      const std::uint64_t had = cert->keep_rows[q];
      double pt[kMaxDim], ph[kMaxDim];
      const double dist = std::sqrt(Relative(p, all + static_cast<size_t>(id) * n, n, pt));
      Unit(pt, dist, n, ph);
      const double as = barrier.Offset(dist) * inv_scale;
      const double lip = culler.PhiLipschitz(dist - rho) * rho;
      Ranges g{};
      bool ranged = false;
      std::uint64_t keep = 0;
      for (const int k : s->open) {
        if (k < 64 ? (had >> k & 1u) == 0 : had != kAllRows) continue;
        const double K = RowK(rows + k * n, ph, n);
        const double phi = ReshapingTerm(K, as, c_A, c_K, cp);
        if (!(phi + lip + kPhiMargin * (std::fabs(phi) + cp) > s->target[k])) continue;
        if (!ranged) g = MakeRanges(dist, dist);
        ranged = true;
        if (Reaches(k, K, phi, lip, g)) keep |= k < 64 ? std::uint64_t{1} << k : kAllRows;
      }
      if (keep != 0) {
        cert->keep[w] = id;
        cert->keep_rows[w] = keep;
        ++w;
      } else {
        s->kept[id] = 0u;
      }
    }
    cert->keep.resize(w);
    cert->keep_rows.resize(w);
  }
};

}  // namespace

namespace {

// Raises best[k] to phi_kj of neighbour `id` (unit vector ph, a^s_j = as) over
// every row, recording the maximiser; branch-free so the loop vectorises. The
// same operations in the same order as RowK and ReshapingTerm.
template <int N>
void RaiseMaxima(const double* rows, int n_p, const double* ph, double as, double c_A, double c_K,
                 double cp, int id, double* best, int* argmax) {
  for (int k = 0; k < n_p; ++k) {
    double K = 0.0;
    for (int a = 0; a < N; ++a) K -= rows[k * N + a] * ph[a];
    const double phi = ReshapingTerm(K, as, c_A, c_K, cp);
    const bool up = phi > best[k];
    best[k] = up ? phi : best[k];
    argmax[k] = up ? id : argmax[k];
  }
}

// Adds the remembered neighbours to S (those not in it yet), entry q on the
// rows of masks[q] (every row when masks is null); an id already in S gains
// the rows.
void AddMemory(int i, const int* memory, const std::uint64_t* masks, int size, int num_points,
               const double* all, int n, CullingScratch* s) {
  if (memory == nullptr) return;
  for (int q = 0; q < size; ++q) {
    const int id = memory[q];
    if (id < 0 || id >= num_points || id == i) continue;
    const std::uint64_t mask = masks == nullptr ? kAllRows : masks[q];
    if (s->stamp[id] == s->epoch) {
      s->rowmask[s->slot[id]] |= mask;
    } else {
      AddToSet(id, all + id * n, n, s, mask);
    }
  }
}

}  // namespace

void NeighborCuller::EvaluateQp(int i, const KdTree& tree, const double* all, const double* v_c,
                                FilterState* state, int* memory, NearCache* near_cache,
                                double clock, FilterWorkspace* ws, CullingScratch* s,
                                FilterResult* out, CullingStats* stats) const {
  const int n = dim_;
  const double* p = all + i * n;
  const FilterParams& fp = filter_.params();
  const bool rp = fp.type == FilterType::kRp;
  const int m_full = na_ - 1 + no_;
  NearSet(i, tree, all, near_cache, clock, s);
  StartSet(all, n, s);
  const int near = static_cast<int>(s->ids.size());
  NoteNearest(p, near, n, s);
  AddMemory(i, memory, nullptr, memory_size_, na_ + no_, all, n, s);
  // Warm start: full numbering -> rows of S (the bound rows go after S).
  const int m0 = static_cast<int>(s->ids.size());
  FilterState local;
  local.braked = state->braked;
  for (int q = 0; q < state->warm.size; ++q) {
    const int idx = state->warm.index[q];
    int row = -1;
    if (idx >= m_full) {
      row = m0 + (idx - m_full);
    } else {
      const int id = idx < i ? idx : idx + 1;
      const auto it = std::lower_bound(s->ids.begin(), s->ids.begin() + near, id);
      if (it != s->ids.begin() + near && *it == id) {
        row = static_cast<int>(it - s->ids.begin());
      } else {
        for (int r = near; r < m0; ++r) {
          if (s->ids[r] == id) row = r;
        }
      }
    }
    if (row >= 0) local.warm.index[local.warm.size++] = row;
  }
  // The bound rows move when S grows: keep the warm start in S's numbering.
  auto shift_bounds = [&](int old_m, int new_m) {
    for (int q = 0; q < local.warm.size; ++q) {
      if (local.warm.index[q] >= old_m) local.warm.index[q] += new_m - old_m;
    }
  };
  bool first_fallback = true;
  for (int round = 0;; ++round) {
    const int m = static_cast<int>(s->ids.size());
    filter_.Evaluate(p, s->coords.data(), m, v_c, &local, ws, out);
    if (out->status != FilterStatus::kOk) break;  // infeasible / singular: hold for all rows
    double xs = 1.0;
    for (int a = 0; a < n; ++a) xs = std::max({xs, std::fabs(v_c[a]), std::fabs(out->v_star[a])});
    if (rp) xs = std::max({xs, fp.delta, std::fabs(out->d)});
    double speed2 = 0.0;
    for (int a = 0; a < n; ++a) speed2 += out->v_star[a] * out->v_star[a];
    s->violated.clear();
    QpCertifier cert{tree,
                     fp.barrier,
                     p,
                     out->v_star.data(),
                     rp ? out->d / fp.delta : 1.0,
                     rp ? out->d : 0.0,
                     rp ? 1.0 / fp.delta : 1.0,
                     xs,
                     rp,
                     std::sqrt(speed2),
                     radius_,
                     radius2_,
                     s,
                     n};
    tree.Search(p, cert);
    if (s->violated.empty()) break;
    if (first_fallback) {
      ++stats->fallbacks;
      first_fallback = false;
    }
    if (round + 1 >= kMaxCullingRounds) {
      ++stats->full_fallbacks;
      FilterState full;
      full.braked = state->braked;
      EvaluateAll(i, all, v_c, &full, ws, s, out);
      state->warm = full.warm;
      stats->rows += m_full;
      return;
    }
    // The most violated rows first (ties by id, so the choice is deterministic).
    const size_t take = std::min<size_t>(s->violated.size(), kMaxRowsPerRound);
    std::partial_sort(s->violated.begin(), s->violated.begin() + take, s->violated.end());
    for (size_t q = 0; q < take; ++q) {
      const int id = s->violated[q].second;
      AddToSet(id, all + id * n, n, s);
    }
    stats->added += static_cast<long>(take);
    shift_bounds(m, static_cast<int>(s->ids.size()));
  }
  stats->rows += static_cast<long>(s->ids.size());
  stats->added += static_cast<long>(m0 - near);
  // Back to the full numbering.
  const int m = static_cast<int>(s->ids.size());
  auto full_row = [&](int row) { return row < m ? FullRow(i, s->ids[row]) : m_full + (row - m); };
  if (memory != nullptr) {
    int q = 0;
    for (int k = 0; k < out->active.size && q < memory_size_; ++k) {
      if (out->active.index[k] < m) memory[q++] = s->ids[out->active.index[k]];
    }
    for (; q < memory_size_; ++q) memory[q] = -1;
  }
  for (int q = 0; q < out->active.size; ++q) out->active.index[q] = full_row(out->active.index[q]);
  for (int q = 0; q < out->conflict.size; ++q) {
    out->conflict.index[q] = full_row(out->conflict.index[q]);
  }
  if (out->singular_neighbor >= 0) out->singular_neighbor = full_row(out->singular_neighbor);
  state->braked = local.braked;
  state->warm.size = 0;
  for (int q = 0; q < local.warm.size; ++q) {
    state->warm.index[state->warm.size++] = full_row(local.warm.index[q]);
  }
}

void NeighborCuller::EvaluateRprf(int i, const KdTree& tree, const double* all, const double* v_c,
                                  FilterState* state, int* memory, CullingCertificate* cert,
                                  NearCache* near_cache, double clock, const int* hint,
                                  FilterWorkspace* ws, CullingScratch* s, FilterResult* out,
                                  CullingStats* stats) const {
  const int n = dim_;
  const double* p = all + i * n;
  // Clock advance since this agent's previous evaluation (certificate rho).
  double step = 0.0;
  if (cert != nullptr) {
    step = cert->seen >= 0.0 ? std::max(clock - cert->seen, 0.0) : 0.0;
    cert->seen = clock;
  }
  if (state->braked) {  // latched: the filter answers without neighbours
    filter_.Evaluate(p, nullptr, 0, v_c, state, ws, out);
    return;
  }
  const FilterParams& fp = filter_.params();
  const BarrierParams& b = fp.barrier;
  const int n_p = static_cast<int>(filter_.basis().rows.rows());
  if (cert != nullptr) cert->Prepare(n_p);
  const double* rows = filter_.rows_major();
  const double c_A = filter_.basis().c_A, c_K = fp.c_K, cp = fp.c_P / fp.delta;
  const double inv_scale = 1.0 / fp.delta;
  NearSet(i, tree, all, near_cache, clock, s);
  StartSet(all, n, s);
  const int near = static_cast<int>(s->ids.size());
  NoteNearest(p, near, n, s);
  // Per-row S (row_bits[k]: remembered maximiser of row k, kept neighbours on
  // the rows they were kept for) needs the certificate: every neighbour
  // beyond R is then either evaluated on row k or bounded by U_k (a culled
  // one, or one in S for other rows only), and a search revisits S. Without
  // one the search skips S, so S is evaluated on every row.
  const bool per_row = cert != nullptr && n_p <= 64;
  AddMemory(i, memory, per_row ? s->row_bits.data() : nullptr, memory_size_, na_ + no_, all, n, s);
  if (cert != nullptr && cert->valid) {
    AddMemory(i, cert->keep.data(), per_row ? cert->keep_rows.data() : nullptr,
              static_cast<int>(cert->keep.size()), na_ + no_, all, n, s);
  }
  const int m0 = static_cast<int>(s->ids.size());
  // Maxima of phi_kj over S, computed exactly as the filter computes them.
  for (int k = 0; k < n_p; ++k) {
    s->best[k] = -kInf;
    s->argmax[k] = -1;
  }
  bool singular = false, some_rows = false;  // some entry of S evaluated on some rows only
  for (int q = 0; q < m0 && !singular; ++q) {
    const double* x = &s->coords[static_cast<size_t>(q) * n];
    double pt[kMaxDim], ph[kMaxDim];
    const double dist = std::sqrt(Relative(p, x, n, pt));
    if (!(dist > kSingularDistance)) {
      singular = true;
      break;
    }
    Unit(pt, dist, n, ph);
    const double as = b.Offset(dist) * inv_scale;
    const std::uint64_t mask = s->rowmask[q];
    if (mask != kAllRows) {
      some_rows = true;
      for (std::uint64_t m = mask; m != 0; m &= m - 1) {
        const int k = __builtin_ctzll(m);
        const double phi = ReshapingTerm(RowK(rows + k * n, ph, n), as, c_A, c_K, cp);
        if (phi > s->best[k]) {
          s->best[k] = phi;
          s->argmax[k] = s->ids[q];
        }
      }
    } else if (n == 2) {
      RaiseMaxima<2>(rows, n_p, ph, as, c_A, c_K, cp, s->ids[q], s->best.data(), s->argmax.data());
    } else {
      RaiseMaxima<3>(rows, n_p, ph, as, c_A, c_K, cp, s->ids[q], s->best.data(), s->argmax.data());
    }
  }
  if (!singular && (m0 < na_ - 1 + no_ || some_rows)) {
    // Rows certified by the global bound or by a live certificate.
    const bool live = cert != nullptr && cert->valid && 2.0 * (clock - cert->clock) <= cert->rho;
    bool all_ok = true;
    s->open.clear();
    for (int k = 0; k < n_p; ++k) {
      const double best = s->best[k];
      const double margin = kPhiMargin * (std::fabs(best) + cp);
      if (phi_bar_ + margin <= best) continue;
      s->open.push_back(k);
      if (!(live && cert->bound[k] + margin <= best)) all_ok = false;
    }
    if (!all_ok) {
      ++stats->fallbacks;
      // Branch-and-bound over the rows the global bound does not certify; with
      // a certificate, over r > R - rho and with each bound widened by how far
      // phi can drift while every agent moves by at most rho / 2.
      // Candidates for the open rows' maxima (another agent's maximisers) raise
      // the running maxima before the search, so that its first targets are
      // close to the final ones; the maxima stay exact (phi computed as for S,
      // the maximisers join S below).
      if (hint != nullptr) {
        for (const int k : s->open) {
          const int id = hint[k];
          if (id < 0 || id >= na_ + no_ || id == i) continue;
          double pt[kMaxDim], ph[kMaxDim];
          const double dist = std::sqrt(Relative(p, all + static_cast<size_t>(id) * n, n, pt));
          if (!(dist > kSingularDistance)) continue;
          Unit(pt, dist, n, ph);
          const double phi =
              ReshapingTerm(RowK(rows + k * n, ph, n), b.Offset(dist) * inv_scale, c_A, c_K, cp);
          if (phi > s->best[k]) {
            s->best[k] = phi;
            s->argmax[k] = id;
          }
        }
      }
      const bool certify = cert != nullptr;
      const double rho = certify ? CertificateRho(step) : 0.0;
      for (int k : s->open) {
        // sigma_k: how far the maximiser's phi may fall over the lifetime (its
        // infimum over the same ranges as the search's bounds), so that it
        // still exceeds the bound later. Only the cost depends on sigma.
        double sigma = 0.0;
        if (certify && s->argmax[k] >= 0) {
          const double* x = all + s->argmax[k] * n;
          double pt[kMaxDim], ph[kMaxDim];
          const double r = std::sqrt(Relative(p, x, n, pt));
          if (r - rho > b.D_s) {
            Unit(pt, r, n, ph);
            const double K = RowK(rows + k * n, ph, n), dK = rho / (r - rho);
            sigma = s->best[k] - PhiLowerBound(std::max(-1.0, K - dK), std::min(1.0, K + dK),
                                               b.Offset(r + rho) * inv_scale,
                                               b.Offset(r - rho) * inv_scale);
            sigma = std::max(sigma, 0.0);
          } else {
            sigma = rho * PhiLipschitz(std::max(r, radius_) - rho);
          }
        }
        s->sigma[k] = sigma;
        s->target[k] = s->best[k] - sigma;
      }
      if (certify) {
        cert->keep.clear();
        cert->keep_rows.clear();
        cert->valid = false;
      }
      const double region = certify ? radius_ - rho : radius_;
      RprfCertifier search{tree,
                           *this,
                           b,
                           rows,
                           c_A,
                           c_K,
                           cp,
                           inv_scale,
                           p,
                           region,
                           region * region,
                           rho,
                           certify ? cert : nullptr,
                           s,
                           all,
                           n};
      const int n_open = static_cast<int>(s->open.size());
      if (static_cast<int>(s->row_pool.size()) < tree.PoolSize(n_open)) {
        s->row_pool.resize(tree.PoolSize(n_p));  // once per world size
      }
      std::copy(s->open.begin(), s->open.end(), s->row_pool.begin());
      tree.SearchOpen(p, search, s->row_pool.data(), n_open);
      if (certify && search.overflow) {
        // The neighbours met before a row's maximiser were kept against a
        // lower target. The maxima are now exact and the targets final: a
        // second pass keeps only what they require.
        for (int id : cert->keep) s->kept[id] = 0u;
        cert->keep.clear();
        cert->keep_rows.clear();
        search.overflow = false;
        search.pruned_full = false;
        std::copy(s->open.begin(), s->open.end(), s->row_pool.begin());
        tree.SearchOpen(p, search, s->row_pool.data(), n_open);
      }
      if (certify && !search.overflow) search.Prune();  // against the final targets
      for (int k : s->open) {
        const int id = s->argmax[k];
        if (id >= 0 && s->stamp[id] != s->epoch) {
          AddToSet(id, all + id * n, n, s);
          ++stats->added;
        }
      }
      if (certify) {
        for (int k = 0; k < n_p; ++k) cert->bound[k] = kInf;
        for (int k : s->open) cert->bound[k] = s->target[k];
        cert->clock = clock;
        cert->rho = rho;
        cert->valid = !search.overflow;
      }
    }
  }
  stats->added += m0 - near;
  stats->rows += static_cast<long>(s->ids.size());
  if (memory != nullptr) {
    for (int k = 0; k < n_p; ++k) memory[k] = s->argmax[k];
  }
  if (singular || s->ids.empty()) {
    filter_.Evaluate(p, s->coords.data(), static_cast<int>(s->ids.size()), v_c, state, ws, out);
    if (out->singular_neighbor >= 0) {
      out->singular_neighbor = FullRow(i, s->ids[out->singular_neighbor]);
    }
    return;
  }
  // best[k] is max_j phi_kj over S, which holds every maximiser: a^r itself.
  filter_.EvaluateReshaped(s->best.data(), v_c, state, ws, out);
}

}  // namespace safeqp
