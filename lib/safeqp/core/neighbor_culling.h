// Exact neighbour culling: each agent's filter sees only the neighbours that
// can change its answer, and the answer is the one with every neighbour.
//
// Notation of SPEC section 3. Agent i at p, neighbour j at x (other agents and
// obstacles alike), r = |x - p|, phat_ij = (p - x) / r, a^s_j = O(r) / delta
// with O(r) = alpha_V(mu(r - D_s) - mu_0) (conventional: a^o_j = O(r)).
// O is strictly decreasing in r (mu decreasing, alpha_V increasing) and tends
// to O_inf = alpha_V(-mu_0) < 0: a far neighbour's row does not vanish.
//
// Near set. N(p) = {j : r_j^2 <= R^2} (R = near_radius > D_s) from one radius
// query of the step's k-d tree (core/spatial_index.h), in increasing j order,
// or from the agent's NearCache (the points within R + skin, skin = R / 4,
// filtered by the same test; valid while the displacement clock advanced by
// at most skin / 2, so that one query serves many evaluations).
// Every j outside N(p) has r > R and so O(r) < O(R).
//
// Conventional and RP. The QP with the rows of a subset S of the neighbours
// has a feasible set containing the full one. If its optimum u = (v*, d)
// satisfies every row outside S, u is feasible for the full QP and, being
// optimal for a relaxation, is the full QP's unique optimum. If the subset QP
// is infeasible, so is the full QP. Row j reads (w = d / delta for RP, w = 1
// for the conventional filter, d = 1 there)
//   f_j(u) = -phat_ij^T v* + a_j d = (x - p)^T v* / r + O(r) w <= 0.
// Over a box B of the tree with r >= r_lo = max(dist(p, B), R) for every
// culled point and r <= r_hi = farthest corner:
//   (x - p)^T v* <= c = sum_a max(v*_a (lo_a - p_a), v*_a (hi_a - p_a)),
//   (x - p)^T v* / r <= min(|v*|, c / r_lo) if c > 0, else c / r_hi,
//   O(r) w <= O(r_lo) w,
// so f_j <= U(B) = that bound + O(r_lo) w, and B holds no violated row when
// U(B) <= 0. The search visits the tree, prunes such boxes, and tests the
// points of the others with the solver's own violation test
// (qp_solver.h: g^T u - h > kFeasibilityTol (|g| xs + |h|)). Violated rows are
// added to S and the QP is solved again, warm-started from the previous active
// set (the kMaxRowsPerRound most violated per round); at most kMaxCullingRounds rounds, then every
// neighbour (never seen in testing). The radius R alone suffices exactly when |v*| <= -O(R) w:
// every far row then holds whatever its direction; otherwise the far rows in the cone ahead of v*
// are examined box by box.
//
// RPRF. The QP has the n_p rows [A^r_k, a^r_k] with a^r_k = max_j phi_kj,
//   phi(K, a) = K a - sat(c_K (c_A - K)) (K a + c_P / delta),
//   K = K_kj = A^r_k^T (x - p) / r in [-1, 1],  a = a^s_j.
// The QP is the full one exactly when the maximum over N(p) plus the added
// neighbours equals the maximum over all neighbours. For the culled ones
// a in (O_inf / delta, O(R) / delta]. phi is affine in a, so its supremum over
// a rectangle [K_lo, K_hi] x [a_lo, a_hi] is attained at a = a_lo or a_hi, and
// for fixed a it is continuous and piecewise in K: K a for K >= c_A; a
// quadratic c_K a K^2 + (a - c_K c_A a + c_K c_P / delta) K - c_K c_A c_P /
// delta for c_A - 1 / c_K < K < c_A; -c_P / delta below. Its maximum over an
// interval is therefore among the interval's ends, the breakpoints inside it
// and the quadratic's vertex when inside: PhiUpperBound evaluates exactly
// those (a rigorous bound up to rounding, covered by a margin of
// 1e-12 (|a^r_k| + c_P / delta)).
//   1. Global test (no query): Phi_bar = sup over K in [-1, 1] and the whole a
//      range, once per filter. Row k is certified when its near maximum
//      exceeds Phi_bar by the margin.
//   2. Otherwise, branch-and-bound over the tree for the uncertified rows:
//      over a box, K lies in [e / r_lo, c / r_hi]-style bounds from the box
//      corners (as above, with A^r_k in place of v*, clipped to [-1, 1]) and
//      a in [O(r_hi), O(r_lo)] / delta; a box is pruned when its bound for
//      every uncertified row is below that row's running maximum by the
//      margin; the points of the others are evaluated and added to S when
//      they raise some row's maximum.
//      The maximiser of each row found this way joins S.
//      Tighter K ranges of a node (each is a valid range, so the bound stays
//      rigorous): in 2-D the node's oriented box (spatial_index.h; the
//      principal axes of its points, so that an arc or a line of agents gets
//      a thin box): seen from p outside it, the directions to the box form an
//      angle interval whose ends are corners, so K lies between the corners'
//      values of K unless the line p + t A^r_k meets the box (t >= 0: K reaches
//      1; t <= 0: -1), and r between the box's near and far distances. In 3-D
//      the box bound above intersected with the cone of the node's ball
//      (|x - c| <= rad, sin beta = rad / |c - p|): K in [cos(theta + beta),
//      cos(theta - beta)] with theta the angle between A^r_k and c - p. K is
//      widened past the rounding of these expressions.
//      Three shortcuts, each never less exact (a row kept open only costs a
//      visit): a node holding row k's running maximiser keeps row k open
//      untested (its bound is at least that point's phi >= best_k >= T_k); a
//      node holding p keeps every row open (r_lo = R there, and the open rows
//      are those below phi_bar); and before any direction, a distance test
//      closes the rows whose target exceeds sup over every K of phi at r_lo:
//      for a < 0, phi grows with a where K >= 0 and falls where K < 0, so
//      that sup is max(phi(clamp(PhiPeak(a_hi), 0, 1), a_hi), phi_neg_bound)
//      with phi_neg_bound = sup over K in [-1, 0] at a = O_inf / delta.
// The filter then evaluates a^r over S with its own code, so a^r, the QP and
// the result are bitwise those of the unculled evaluation (the maximum does
// not depend on the order, and phi is computed by the same function).
//
// Certificates (RPRF, optional, per agent). Between control updates agents
// move little, so a search can be made to hold for a while: it runs over the
// region r > R - rho and bounds every value a neighbour of the region can take
// while its position relative to p moves by at most rho. Such a move keeps r
// in [r - rho, r + rho] and changes K by at most rho / (r - rho) (|grad K| =
// sqrt(1 - K^2) / r <= 1 / r), so the node and point bounds above are taken
// over K widened by rho / (r_lo - rho) and a in [O(r_hi + rho), O(r_lo - rho)]
// / delta: the same rigorous supremum over a larger rectangle. (This is
// tighter than a Lipschitz bound: near the peak of phi in K, where the far
// field's near-ties are, phi hardly moves with K.) Every neighbour whose bound
// reaches the row's target T_k is kept, T_k being the largest infimum over its
// own rectangle (PhiLowerBound) of the row maximisers met so far, so that the
// maximiser itself is likely to stay above it (only the cost depends on T_k;
// it only rises, so a node pruned earlier stays pruned). Neighbours met before
// a row's maximiser were kept against a lower target: after the search the
// kept list is tested again against the final targets (Prune: the dropped
// rows fail the test every culled neighbour passes), and when the list fills
// up and pruning frees too little, the search runs a second time with the
// final targets. Hints (another agent's maximisers, in the engine the
// previous agent of the chunk) raise the rows' maxima before the search so
// that its targets start close to the final ones. U_k =
// T_k then bounds phi_kj of every other neighbour of the region as long as
// each relative position moves by at most rho. The run's displacement clock
// (sum over steps of the largest displacement of any agent) bounds that
// motion by twice its advance. A later evaluation whose S holds the kept
// neighbours and whose row maxima satisfy U_k + margin <= a^r_k over S needs
// no search (a culled neighbour now was in the region then: r changed by at
// most rho). Each certificate has its own rho, chosen when it is issued from
// how far the clock advanced since the agent's previous evaluation (step):
// rho = min(rho_max, max(rho_min, 2 kCertificateLife step)), so that it lives
// about kCertificateLife evaluations whatever the agents' speed (a fixed rho
// died after every step once agents moved rho / 2 per step), with
// rho_min = 0.0025 (R - D_s) (at rest) and rho_max = 0.01 (R - D_s)
// (R - 2 rho > D_s). Any rho is exact; only the cost depends on it. A
// certificate that would keep more than kMaxKeep neighbours is not issued (the
// evaluation is still exact).
//
// Rows per neighbour (RPRF with a certificate, n_p <= 64). Only the near set
// (r <= R) is evaluated on every row; a remembered maximiser of row k on row k
// and a kept neighbour on the rows it was kept for (phi + drift reached T_k).
// Exact for the same reason as the certificate: beyond R every neighbour is
// either evaluated on row k or bounded by U_k (culled, or in S for other rows
// only, or pruned with its box), and the branch-and-bound revisits S; when S
// holds every neighbour on some rows only, the certification still runs. The
// search itself carries the rows still open down the tree (KdTree::SearchOpen).
//
// Row numbering. Results (active rows, conflicts, singular neighbour) are
// reported in the full numbering of safety_filter.h: agents other than i in
// increasing order, then obstacles, then the bound rows.
//
// Cost. Per evaluation: one radius query, the filter on |S| rows, and the
// certification; when the global test passes (dense crowds) no further query.
// Counters of how often the fallback (branch-and-bound for RPRF, a re-solve
// for RP and conventional, every neighbour) ran are reported per run.
//
// Thread safety: a NeighborCuller is immutable and shared; CullingScratch is
// per thread.
#ifndef SAFEQP_CORE_NEIGHBOR_CULLING_H_
#define SAFEQP_CORE_NEIGHBOR_CULLING_H_

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include "safeqp/core/enum_names.h"
#include "safeqp/core/problem.h"
#include "safeqp/core/safety_filter.h"
#include "safeqp/core/spatial_index.h"

namespace safeqp {

/// Most re-solve rounds of RP / conventional before every neighbour is used.
constexpr int kMaxCullingRounds = 16;
/// Most violated rows added per round (the most violated first).
constexpr int kMaxRowsPerRound = 8;

/// How each agent's neighbours are chosen. Plain value type.
struct CullingConfig {
  enum class Mode : std::int8_t {
    kExact,  ///< Near set + certificate (file comment): the unculled answer, fast.
    kNone,   ///< Every neighbour, every evaluation (the reference).
  };
  Mode mode = Mode::kExact;
  /// Near-set radius R, m; 0 selects the default max(3 D_s, 4 D). Must exceed D_s.
  double near_radius = 0.0;
  /// Paths "mode", "near_radius" (relative to the culling block).
  Problems Validate(double D_s) const;
  /// R for a barrier (the default when near_radius is 0).
  double Radius(const BarrierParams& b) const;
};
/// The one name table of the culling modes ("exact", "none"), read by
/// ToString and the scenario loader.
inline const EnumNames<CullingConfig::Mode>& CullingModeNames() {
  static const EnumNames<CullingConfig::Mode> names = {{"exact", CullingConfig::Mode::kExact},
                                                       {"none", CullingConfig::Mode::kNone}};
  return names;
}
const char* ToString(CullingConfig::Mode m);

/// Per-thread scratch of NeighborCuller::Evaluate. Sized for a world once.
struct CullingScratch {
  /// For a world of `num_points` agents and obstacles, positions of `dim`
  /// entries and a filter with `basis_rows` rows of A^r (0 for RP).
  CullingScratch(int num_points, int dim, int basis_rows);
  std::vector<int> ids;         ///< Neighbour ids of S in row order.
  std::vector<double> coords;   ///< Their positions, |S| x dim.
  std::vector<unsigned> stamp;  ///< stamp[id] == epoch: id is in S.
  unsigned epoch = 0;
  std::vector<double> best;    ///< Running maxima of a^r_k (RPRF).
  std::vector<int> argmax;     ///< Neighbour id attaining best[k] (RPRF).
  std::vector<double> target;  ///< best[k] - sigma[k] (RPRF certificates).
  std::vector<double> sigma;   ///< Slack a certificate leaves row k (RPRF).
  std::vector<unsigned> kept;  ///< kept[id] == epoch: id joined the certificate.
  std::vector<int> open;       ///< Rows k not yet certified (RPRF).
  std::vector<int> row_pool;   ///< Open-row lists of KdTree::SearchOpen (RPRF).
  /// Per entry of S: the rows of A^r it is evaluated on (bit k; all bits:
  /// every row). RPRF with a certificate and n_p <= 64 only; see EvaluateRprf.
  std::vector<std::uint64_t> rowmask;
  std::vector<int> slot;  ///< slot[id]: position of id in S (when stamped).
  /// Bit k for row k (k < 64): the rows of each remembered maximiser (RPRF).
  std::vector<std::uint64_t> row_bits;
  std::vector<std::pair<double, int>> violated;  ///< Culled rows violated (RP).
  /// After Evaluate, when near_known: the point of the near set nearest to the
  /// agent (ties: the smallest id; -1 when the near set is empty) and its squared
  /// distance, computed as KdTree::Nearest computes it. The near set holds every
  /// point with r^2 <= R^2, so for any bound2 <= R^2 this is KdTree::Nearest's
  /// answer (the simulator's metrics use it instead of a second query).
  bool near_known = false;
  int near_nearest = -1;
  double near_nearest_d2 = 0.0;
};

/// Most neighbours a certificate keeps (beyond: no certificate this time).
constexpr int kMaxKeep = 64;
/// Evaluations a certificate is meant to live at the agents' current speed.
constexpr int kCertificateLife = 3;

/// Per-agent RPRF certificate kept between evaluations (file comment,
/// "Certificates"). Its storage is allocated once, by Prepare, and never
/// reallocates. A default-constructed one holds none yet: the culler prepares
/// it at the agent's first evaluation, so an engine's per-agent certificates
/// are allocated in its parallel pass rather than one by one before the run.
struct CullingCertificate {
  /// basis_rows > 0 prepares the storage at once.
  explicit CullingCertificate(int basis_rows = 0) {
    if (basis_rows > 0) Prepare(basis_rows);
  }
  /// Sizes the storage for a basis of `basis_rows` rows (no-op when it is).
  void Prepare(int basis_rows) {
    if (static_cast<int>(bound.size()) == basis_rows) return;
    bound.assign(basis_rows, 0.0);
    keep.reserve(kMaxKeep);
    keep_rows.reserve(kMaxKeep);
  }
  // Copies of a prepared certificate keep the reserved capacity (a vector
  // copy would not).
  CullingCertificate(const CullingCertificate& o)
      : bound(o.bound), clock(o.clock), rho(o.rho), seen(o.seen), valid(o.valid) {
    if (!bound.empty()) {
      keep.reserve(kMaxKeep);
      keep_rows.reserve(kMaxKeep);
    }
    keep = o.keep;
    keep_rows = o.keep_rows;
  }
  CullingCertificate& operator=(const CullingCertificate& o) {
    if (!o.bound.empty()) {
      keep.reserve(kMaxKeep);
      keep_rows.reserve(kMaxKeep);
    }
    keep = o.keep;
    keep_rows = o.keep_rows;
    bound = o.bound;
    clock = o.clock;
    rho = o.rho;
    seen = o.seen;
    valid = o.valid;
    return *this;
  }
  std::vector<int> keep;  ///< Neighbours held in S while valid.
  /// Per kept neighbour: the rows it was kept for (bit k; n_p <= 64).
  std::vector<std::uint64_t> keep_rows;
  std::vector<double> bound;  ///< U_k per row; +inf: row not covered.
  double clock = 0.0;         ///< Displacement clock when issued, m.
  double rho = 0.0;           ///< Lifetime radius: live while 2 (clock - this clock) <= rho, m.
  double seen = -1.0;         ///< Clock at the agent's previous evaluation (-1: none), m.
  bool valid = false;
};

/// Per-agent cache of the near set (a Verlet list), kept between evaluations:
/// the points within R + skin when it was filled. While the displacement
/// clock advanced by at most skin / 2 since, no relative position moved by
/// more than skin, so every point now within R is in it, and the near set is
/// the list filtered by r^2 <= R^2 (the same test, bit for bit, as the radius
/// query's). Capacity grows to the largest list seen, then stays.
struct NearCache {
  std::vector<int> ids;  ///< Increasing.
  double clock = 0.0;    ///< Displacement clock when filled, m.
  bool valid = false;
};

/// Counters of one run (summed over evaluations).
struct CullingStats {
  long evaluations = 0;
  long fallbacks = 0;       ///< Evaluations that needed more than the near set's test.
  long full_fallbacks = 0;  ///< Evaluations that fell back to every neighbour.
  long rows = 0;            ///< Neighbour rows handed to the filter, summed.
  long added = 0;           ///< Rows added beyond the near set, summed.
  void Add(const CullingStats& o) {
    evaluations += o.evaluations;
    fallbacks += o.fallbacks;
    full_fallbacks += o.full_fallbacks;
    rows += o.rows;
    added += o.added;
  }
};

/// Evaluates one agent's filter on a snapshot with exact culling.
class NeighborCuller {
 public:
  /// `filter` outlives the culler; points of the index: agents 0..num_agents-1,
  /// then obstacles.
  NeighborCuller(const SafetyFilter& filter, const CullingConfig& config, int num_agents,
                 int num_obstacles);

  /// Agent `i` at tree point i with command v_c. `all` holds every point
  /// (num_points x dim, row-major, the array the tree was built from). The
  /// result and state->warm use the full row numbering (file comment).
  /// Never allocates once `ws` and `scratch` are sized for the world.
  /// `memory` (null, or memory_size() entries, -1 for none, per agent, kept between
  /// evaluations) names the neighbours that bound the previous answer (RP:
  /// the active rows; RPRF: the maximiser of each a^r_k); they join the near
  /// set, so the certificate usually succeeds at once. Any content is correct;
  /// only the cost depends on it.
  /// `cert` (RPRF, may be null: then every evaluation certifies itself)
  /// carries a certificate between evaluations; `clock` is the run's
  /// displacement clock: the sum over integration steps of the largest
  /// displacement of any agent in that step (m), non-decreasing.
  /// `hint` (RPRF, may be null: memory_size() entries, -1 for none) names
  /// candidate maximisers of each a^r_k, e.g. another agent's memory; when a
  /// search runs they raise its first targets. Any content is correct; only
  /// the cost depends on it.
  /// `near_cache` (may be null: a radius query every evaluation) caches agent i's
  /// near set between evaluations (NearCache; needs `clock`).
  void Evaluate(int i, const KdTree& tree, const double* all, const double* v_c, FilterState* state,
                int* memory, FilterWorkspace* ws, CullingScratch* scratch, FilterResult* out,
                CullingStats* stats, CullingCertificate* cert = nullptr, double clock = 0.0,
                const int* hint = nullptr, NearCache* near_cache = nullptr) const;
  /// Entries of the per-agent memory.
  int memory_size() const { return memory_size_; }

  double near_radius() const { return radius_; }
  /// Skin of the near-set cache (NearCache), m: 0.25 R.
  double near_skin() const { return skin_; }
  /// Sup of phi over every culled neighbour (RPRF; see file comment).
  double global_phi_bound() const { return phi_bar_; }
  /// Sup of phi over K in [-1, 0] at a = O_inf / delta: for a < 0 phi falls
  /// with a where K < 0, so it bounds phi there for every culled neighbour (RPRF).
  double phi_neg_bound() const { return phi_neg_; }
  /// Supremum of phi over [K_lo, K_hi] x [a_lo, a_hi] (file comment).
  double PhiUpperBound(double K_lo, double K_hi, double a_lo, double a_hi) const;
  /// For a < 0, phi(., a) is constant (-c_P / delta) below c_A - 1 / c_K and
  /// unimodal above: its maximum over an interval is at the interval's point
  /// nearest to PhiPeak(a). For K >= 0 phi grows with a, for K < 0 it falls.
  /// So over [K_lo, K_hi] x [a_lo, a_hi] with a_hi < 0 the supremum is
  /// max(phi(clamp(PhiPeak(a_hi), max(K_lo, 0), K_hi), a_hi),
  ///     phi(clamp(PhiPeak(a_lo), K_lo, min(K_hi, 0)), a_lo)): two evaluations
  /// (the fast path of the branch-and-bound; equal to PhiUpperBound there).
  double PhiPeak(double a) const;
  /// Infimum of phi over [K_lo, K_hi] x [a_lo, a_hi] (RPRF; the same
  /// candidates as PhiUpperBound, and the vertex when the quadratic piece is
  /// convex, a > 0).
  double PhiLowerBound(double K_lo, double K_hi, double a_lo, double a_hi) const;
  /// Lipschitz constant of (x_j - p_i) -> phi_kj over |x_j - p_i| >= r > D_s.
  double PhiLipschitz(double r) const;
  /// Smallest certificate lifetime radius rho_min (m; see "Certificates").
  double rho() const { return rho_; }
  /// Largest certificate lifetime radius rho_max (m).
  double max_rho() const { return rho_max_; }
  /// The rho a certificate issued now gets when the clock advanced by `step`
  /// since the agent's previous evaluation.
  double CertificateRho(double step) const {
    return std::min(rho_max_, std::max(rho_, 2.0 * kCertificateLife * step));
  }
  double PhiUpperBoundNegative(double K_lo, double K_hi, double a_lo, double a_hi, double peak_lo,
                               double peak_hi) const;

 private:
  void EvaluateAll(int i, const double* all, const double* v_c, FilterState* state,
                   FilterWorkspace* ws, CullingScratch* s, FilterResult* out) const;
  void EvaluateQp(int i, const KdTree& tree, const double* all, const double* v_c,
                  FilterState* state, int* memory, NearCache* near_cache, double clock,
                  FilterWorkspace* ws, CullingScratch* s, FilterResult* out,
                  CullingStats* stats) const;
  void EvaluateRprf(int i, const KdTree& tree, const double* all, const double* v_c,
                    FilterState* state, int* memory, CullingCertificate* cert,
                    NearCache* near_cache, double clock, const int* hint, FilterWorkspace* ws,
                    CullingScratch* s, FilterResult* out, CullingStats* stats) const;
  /// s->ids = agent i's near set in increasing id order (from `near` when
  /// live, else a radius query, refilling `cache`).
  void NearSet(int i, const KdTree& tree, const double* all, NearCache* near_cache, double clock,
               CullingScratch* s) const;
  /// Full row index of neighbour id (agent i's numbering), bound rows after.
  int FullRow(int i, int id) const { return id < i ? id : id - 1; }

  const SafetyFilter& filter_;
  CullingConfig config_;
  int na_, no_, dim_;
  double radius_ = 0.0, radius2_ = 0.0, skin_ = 0.0;
  double phi_bar_ = 0.0, phi_neg_ = 0.0;
  double c_A_ = 0.0, c_K_ = 1.0, cp_ = 0.0;
  double rho_ = 0.0, rho_max_ = 0.0, phi_dk_ = 0.0, alpha_slope_ = 0.0;
  int memory_size_ = kMaxQpVars;
};

// Inline: the culling search evaluates these at every node or point it visits.
inline double NeighborCuller::PhiLipschitz(double r) const {
  const BarrierParams& b = filter_.params().barrier;
  // |grad K| <= 1 / r; |d a / d r| = alpha_V' |mu'(r - D_s)| / delta, both
  // largest at the smallest r (mu' and alpha_V' are monotone on the range).
  const double s = r - b.D_s;
  const double mu_slope =
      b.mu == MuFamily::kInverse ? 1.0 / (r * r) : b.mu_k * std::exp(-b.mu_k * s) / b.D_s;
  return phi_dk_ / r + alpha_slope_ * mu_slope / filter_.params().delta;
}
inline double NeighborCuller::PhiPeak(double a) const {
  // Vertex of the concave quadratic piece, clamped to that piece.
  const double k1 = c_A_ - 1.0 / c_K_;
  const double kv = -(a - c_K_ * c_A_ * a + c_K_ * cp_) / (2.0 * c_K_ * a);
  return std::min(std::max(kv, std::max(k1, -1.0)), c_A_);
}
inline double NeighborCuller::PhiUpperBoundNegative(double K_lo, double K_hi, double a_lo,
                                                    double a_hi, double peak_lo,
                                                    double peak_hi) const {
  double best = -std::numeric_limits<double>::infinity();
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

}  // namespace safeqp

#endif  // SAFEQP_CORE_NEIGHBOR_CULLING_H_
