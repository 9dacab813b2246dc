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

std::string Num(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

}  // namespace

const char* ToString(CullingConfig::Mode m) {
  return m == CullingConfig::Mode::kExact ? "exact" : "none";
}

Problems CullingConfig::Validate(double D_s) const {
  Problems out;
  if (!std::isfinite(near_radius) || near_radius < 0 ||
      (near_radius > 0 && !(near_radius > D_s))) {
    out.push_back({"near_radius", "must be 0 (automatic) or a number > D_s = " + Num(D_s) +
                                      " m (got " + Num(near_radius) + ")"});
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
  violated.reserve(num_points);
  open.reserve(std::max(basis_rows, 0));
}

NeighborCuller::NeighborCuller(const SafetyFilter& filter, const CullingConfig& config,
                               int num_agents, int num_obstacles)
    : filter_(filter), config_(config), na_(num_agents), no_(num_obstacles), dim_(filter.dim()) {
  const BarrierParams& b = filter.params().barrier;
  radius_ = config.Radius(b);
  radius2_ = radius_ * radius_;
  if (filter.params().type == FilterType::kRprf) {
    const double delta = filter.params().delta;
    const double mu0 = 1.0 / b.D_s;
    // Culled neighbours: a in (alpha_V(-mu_0), O(R)] / delta.
    phi_bar_ = PhiUpperBound(-1.0, 1.0, b.Alpha(-mu0) / delta, b.Offset(radius_) / delta);
    memory_size_ = static_cast<int>(filter.basis().rows.rows());
    c_A_ = filter.basis().c_A;
    c_K_ = filter.params().c_K;
    cp_ = filter.params().c_P / delta;
  }
}

double NeighborCuller::PhiUpperBound(double K_lo, double K_hi, double a_lo, double a_hi) const {
  const FilterParams& fp = filter_.params();
  const double c_A = filter_.basis().c_A, c_K = fp.c_K, cp = fp.c_P / fp.delta;
  const double k1 = c_A - 1.0 / c_K;  // below: sat = 1
  double best = -kInf;
  for (const double a : {a_lo, a_hi}) {
    auto eval = [&](double K) { best = std::max(best, ReshapingTerm(K, a, c_A, c_K, cp)); };
    eval(K_lo);
    eval(K_hi);
    if (c_A > K_lo && c_A < K_hi) eval(c_A);
    if (k1 > K_lo && k1 < K_hi) eval(k1);
    if (a < 0.0) {
      // Vertex of the concave quadratic piece on (max(K_lo, k1), min(K_hi, c_A)).
      const double kv = -(a - c_K * c_A * a + c_K * cp) / (2.0 * c_K * a);
      if (kv > std::max(K_lo, k1) && kv < std::min(K_hi, c_A)) eval(kv);
    }
  }
  return best;
}

double NeighborCuller::PhiPeak(double a) const {
  // Vertex of the concave quadratic piece, clamped to that piece.
  const double k1 = c_A_ - 1.0 / c_K_;
  const double kv = -(a - c_K_ * c_A_ * a + c_K_ * cp_) / (2.0 * c_K_ * a);
  return std::min(std::max(kv, std::max(k1, -1.0)), c_A_);
}

double NeighborCuller::PhiUpperBoundNegative(double K_lo, double K_hi, double a_lo, double a_hi,
                                             double peak_lo, double peak_hi) const {
  double best = -kInf;
  if (K_hi >= 0.0) {
    const double K = std::min(std::max(peak_hi, std::max(K_lo, 0.0)), K_hi);
    best = ReshapingTerm(K, a_hi, c_A_, c_K_, cp_);
  }
  if (K_lo < 0.0) {
    const double K = std::min(std::max(peak_lo, K_lo), std::min(K_hi, 0.0));
    best = std::max(best, ReshapingTerm(K, a_lo, c_A_, c_K_, cp_));
  }
  return best;
}

void NeighborCuller::Evaluate(int i, const KdTree& tree, const double* all, const double* v_c,
                              FilterState* state, int* memory, FilterWorkspace* ws,
                              CullingScratch* scratch, FilterResult* out,
                              CullingStats* stats) const {
  ++stats->evaluations;
  if (config_.mode == CullingConfig::Mode::kNone) {
    EvaluateAll(i, all, v_c, state, ws, scratch, out);
    stats->rows += na_ - 1 + no_;
    return;
  }
  if (++scratch->epoch == 0) {  // wrapped: clear the stamps once
    std::fill(scratch->stamp.begin(), scratch->stamp.end(), 0u);
    scratch->epoch = 1;
  }
  if (filter_.params().type == FilterType::kRprf) {
    EvaluateRprf(i, tree, all, v_c, state, memory, ws, scratch, out, stats);
  } else {
    EvaluateQp(i, tree, all, v_c, state, memory, ws, scratch, out, stats);
  }
}

void NeighborCuller::EvaluateAll(int i, const double* all, const double* v_c, FilterState* state,
                                 FilterWorkspace* ws, CullingScratch* s, FilterResult* out) const {
  const int n = dim_;
  s->coords.clear();
  for (int id = 0; id < na_ + no_; ++id) {
    if (id == i) continue;
    s->coords.insert(s->coords.end(), all + id * n, all + (id + 1) * n);
  }
  filter_.Evaluate(all + i * n, s->coords.data(), na_ - 1 + no_, v_c, state, ws, out);
}

namespace {

// Gathers the positions of s->ids into s->coords.
void Gather(const double* all, int n, CullingScratch* s) {
  s->coords.clear();
  for (int id : s->ids) s->coords.insert(s->coords.end(), all + id * n, all + (id + 1) * n);
}

// Adds id to S.
void AddToSet(int id, const double* x, int n, CullingScratch* s) {
  s->stamp[id] = s->epoch;
  s->ids.push_back(id);
  s->coords.insert(s->coords.end(), x, x + n);
}

// Conventional / RP: finds the culled rows the solution u violates.
struct QpCertifier {
  const KdTree& tree;
  const BarrierParams& barrier;
  const double* p;
  const double* v;     // v*
  double w;            // d / delta (RP) or 1 (conventional)
  double d;            // d (RP) or 0 (conventional)
  double inv_scale;    // 1 / delta (RP) or 1
  double xs;           // solver's scale max(1, |q|_inf, |x|_inf)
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
    double d2 = 0.0;
    for (int a = 0; a < n; ++a) {
      pt[a] = p[a] - x[a];
      d2 += pt[a] * pt[a];
    }
    const double dist = std::sqrt(d2);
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
// neighbours, adding those that raise one.
struct RprfCertifier {
  const KdTree& tree;
  const NeighborCuller& culler;
  const BarrierParams& barrier;
  const double* rows;  // A^r, n_p x n
  double c_A, c_K, cp, inv_scale;
  const double* p;
  double R, R2;
  CullingScratch* s;
  int n;

  bool Visit(const KdTree::Node& nd) const {
    const double far2 = tree.BoxFarDistance2(nd, p);
    if (far2 <= R2) return false;
    const double r_lo = std::max(std::sqrt(tree.BoxDistance2(nd, p)), R);
    const double r_hi = std::sqrt(far2);
    const double a_hi = barrier.Offset(r_lo) * inv_scale;
    const double a_lo = barrier.Offset(r_hi) * inv_scale;
    // r > R > D_s: every culled a is negative (the fast bound's premise).
    const bool negative = a_hi < 0.0;
    const double peak_hi = negative ? culler.PhiPeak(a_hi) : 0.0;
    const double peak_lo = negative ? culler.PhiPeak(a_lo) : 0.0;
    for (int k : s->open) {
      const double* ak = rows + k * n;
      double c = 0.0, e = 0.0;
      for (int a = 0; a < n; ++a) {
        const double u = ak[a] * (nd.lo[a] - p[a]), v = ak[a] * (nd.hi[a] - p[a]);
        c += std::max(u, v);
        e += std::min(u, v);
      }
      const double K_hi = c > 0.0 ? std::min(1.0, c / r_lo) : c / r_hi;
      const double K_lo = e < 0.0 ? std::max(-1.0, e / r_lo) : e / r_hi;
      const double best = s->best[k];
      const double bound =
          negative ? culler.PhiUpperBoundNegative(K_lo, K_hi, a_lo, a_hi, peak_lo, peak_hi)
                   : culler.PhiUpperBound(K_lo, K_hi, a_lo, a_hi);
      if (bound + kPhiMargin * (std::fabs(best) + cp) > best) {
        return true;
      }
    }
    return false;
  }
  void Point(int slot) {
    const int id = tree.Id(slot);
    if (s->stamp[id] == s->epoch) return;
    const double* x = tree.Point(slot);
    double pt[kMaxDim], ph[kMaxDim];
    double d2 = 0.0;
    for (int a = 0; a < n; ++a) {
      pt[a] = p[a] - x[a];
      d2 += pt[a] * pt[a];
    }
    const double dist = std::sqrt(d2);
    const double inv = 1.0 / dist;
    for (int a = 0; a < n; ++a) ph[a] = pt[a] * inv;
    const double as = barrier.Offset(dist) * inv_scale;
    for (int k : s->open) {
      const double* ak = rows + k * n;
      double K = 0.0;
      for (int a = 0; a < n; ++a) K -= ak[a] * ph[a];
      const double phi = ReshapingTerm(K, as, c_A, c_K, cp);
      if (phi > s->best[k]) {
        s->best[k] = phi;
        s->argmax[k] = id;
      }
    }
  }
};

}  // namespace

namespace {

// Adds the remembered neighbours to S (those not in it yet).
void AddMemory(int i, const int* memory, int size, int num_points, const double* all, int n,
               CullingScratch* s) {
  if (memory == nullptr) return;
  for (int q = 0; q < size; ++q) {
    const int id = memory[q];
    if (id < 0 || id >= num_points || id == i || s->stamp[id] == s->epoch) continue;
    AddToSet(id, all + id * n, n, s);
  }
}

}  // namespace

void NeighborCuller::EvaluateQp(int i, const KdTree& tree, const double* all, const double* v_c,
                                FilterState* state, int* memory, FilterWorkspace* ws,
                                CullingScratch* s, FilterResult* out, CullingStats* stats) const {
  const int n = dim_;
  const double* p = all + i * n;
  const FilterParams& fp = filter_.params();
  const bool rp = fp.type == FilterType::kRp;
  const int m_full = na_ - 1 + no_;
  s->ids.clear();
  tree.RadiusQuery(p, radius2_, i, &s->ids);
  for (int id : s->ids) s->stamp[id] = s->epoch;
  Gather(all, n, s);
  const int near = static_cast<int>(s->ids.size());
  AddMemory(i, memory, memory_size_, na_ + no_, all, n, s);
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
                                  FilterState* state, int* memory, FilterWorkspace* ws,
                                  CullingScratch* s, FilterResult* out,
                                  CullingStats* stats) const {
  const int n = dim_;
  const double* p = all + i * n;
  if (state->braked) {  // latched: the filter answers without neighbours
    filter_.Evaluate(p, nullptr, 0, v_c, state, ws, out);
    return;
  }
  const FilterParams& fp = filter_.params();
  const BarrierParams& b = fp.barrier;
  const int n_p = static_cast<int>(filter_.basis().rows.rows());
  const double* rows = filter_.rows_major();
  const double c_A = filter_.basis().c_A, c_K = fp.c_K, cp = fp.c_P / fp.delta;
  const double inv_scale = 1.0 / fp.delta;
  s->ids.clear();
  tree.RadiusQuery(p, radius2_, i, &s->ids);
  for (int id : s->ids) s->stamp[id] = s->epoch;
  Gather(all, n, s);
  const int near = static_cast<int>(s->ids.size());
  AddMemory(i, memory, memory_size_, na_ + no_, all, n, s);
  const int m0 = static_cast<int>(s->ids.size());
  // Maxima of phi_kj over S, computed exactly as the filter computes them.
  for (int k = 0; k < n_p; ++k) {
    s->best[k] = -kInf;
    s->argmax[k] = -1;
  }
  bool singular = false;
  for (int q = 0; q < m0 && !singular; ++q) {
    const double* x = &s->coords[static_cast<size_t>(q) * n];
    double pt[kMaxDim], ph[kMaxDim];
    double d2 = 0.0;
    for (int a = 0; a < n; ++a) {
      pt[a] = p[a] - x[a];
      d2 += pt[a] * pt[a];
    }
    const double dist = std::sqrt(d2);
    if (!(dist > kSingularDistance)) {
      singular = true;
      break;
    }
    const double inv = 1.0 / dist;
    for (int a = 0; a < n; ++a) ph[a] = pt[a] * inv;
    const double as = b.Offset(dist) * inv_scale;
    for (int k = 0; k < n_p; ++k) {
      const double* ak = rows + k * n;
      double K = 0.0;
      for (int a = 0; a < n; ++a) K -= ak[a] * ph[a];
      const double phi = ReshapingTerm(K, as, c_A, c_K, cp);
      if (phi > s->best[k]) {
        s->best[k] = phi;
        s->argmax[k] = s->ids[q];
      }
    }
  }
  if (!singular && m0 < na_ - 1 + no_) {
    s->open.clear();
    for (int k = 0; k < n_p; ++k) {
      const double best = s->best[k];
      if (!(phi_bar_ + kPhiMargin * (std::fabs(best) + cp) <= best)) s->open.push_back(k);
    }
    if (!s->open.empty()) {
      ++stats->fallbacks;
      RprfCertifier cert{tree, *this, b, rows, c_A, c_K, cp, inv_scale, p, radius_, radius2_, s, n};
      tree.Search(p, cert);
      for (int k : s->open) {
        const int id = s->argmax[k];
        if (id >= 0 && s->stamp[id] != s->epoch) {
          AddToSet(id, all + id * n, n, s);
          ++stats->added;
        }
      }
    }
  }
  stats->added += m0 - near;
  stats->rows += static_cast<long>(s->ids.size());
  if (memory != nullptr) {
    for (int k = 0; k < n_p; ++k) memory[k] = s->argmax[k];
  }
  filter_.Evaluate(p, s->coords.data(), static_cast<int>(s->ids.size()), v_c, state, ws, out);
  if (out->singular_neighbor >= 0) out->singular_neighbor = FullRow(i, s->ids[out->singular_neighbor]);
}

}  // namespace safeqp
