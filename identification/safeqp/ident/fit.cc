#include "safeqp/ident/fit.h"

#include <ceres/ceres.h>

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <complex>
#include <limits>
#include <numeric>
#include <sstream>

namespace safeqp::ident {

const EnumNames<FitStatus>& FitStatusNames() {
  static const EnumNames<FitStatus> names = {{"converged", FitStatus::kConverged},
                                             {"iteration limit", FitStatus::kIterationLimit},
                                             {"failed", FitStatus::kFailed}};
  return names;
}

const char* ToString(FitStatus s) { return EnumToString(FitStatusNames(), s); }

namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

// The signal the subspace step sees: (u_k, y_k), k < N. Position data: the
// step-mean velocity (p_k+1 - p_k) / h_k with u_k (N = T - 1).
void InitSignals(const Segment& s, bool position, MatrixXd* u, MatrixXd* y) {
  if (!position) {
    *u = s.u;
    *y = s.y;
    return;
  }
  const int N = s.samples() - 1;
  *u = s.u.topRows(N);
  y->resize(N, s.y.cols());
  for (int k = 0; k < N; ++k) y->row(k) = (s.y.row(k + 1) - s.y.row(k)) / (s.t[k + 1] - s.t[k]);
}

// Per-segment precomputation shared by the LS steps and Ceres.
// The criterion signal: the outputs (T x p), or with `increments` the step-mean
// velocities (y_k+1 - y_k) / h_k ((T - 1) x p) of position outputs.
struct SegData {
  const Segment* seg;
  StepPlan plan;
  std::vector<double> u;  // T x m row-major
  std::vector<double> y;  // T x p row-major
  std::vector<double> zero_u;
  std::vector<double> inv_h;   // T - 1
  std::vector<double> target;  // criterion of the measurement
  bool increments = false;
  int T;
  int Rows(int p) const { return increments ? (T - 1) * p : T * p; }
  template <typename S>
  void Criterion(const S* y_sim, int p, S* out) const {
    if (!increments) {
      for (int i = 0; i < T * p; ++i) out[i] = y_sim[i];
      return;
    }
    for (int k = 0; k + 1 < T; ++k) {
      for (int a = 0; a < p; ++a)
        out[k * p + a] = (y_sim[(k + 1) * p + a] - y_sim[k * p + a]) * inv_h[k];
    }
  }
};

std::vector<SegData> Prepare(const Dataset& data, bool increments) {
  std::vector<SegData> out;
  for (const Segment& s : data.segments) {
    if (s.validation) continue;
    SegData d;
    d.seg = &s;
    d.plan = MakeStepPlan(s.t);
    d.T = s.samples();
    d.u.resize(d.T * data.m);
    d.y.resize(d.T * data.p);
    for (int k = 0; k < d.T; ++k) {
      for (int a = 0; a < data.m; ++a) d.u[k * data.m + a] = s.u(k, a);
      for (int a = 0; a < data.p; ++a) d.y[k * data.p + a] = s.y(k, a);
    }
    d.zero_u.assign(d.T * data.m, 0.0);
    d.increments = increments && data.position;
    for (int k = 0; k + 1 < d.T; ++k) d.inv_h.push_back(1.0 / (s.t[k + 1] - s.t[k]));
    d.target.resize(d.Rows(data.p));
    d.Criterion(d.y.data(), data.p, d.target.data());
    out.push_back(std::move(d));
  }
  return out;
}

// theta layout helpers.
double* BPart(const ModalStructure& s, std::vector<double>& th) {
  return th.data() + s.num_mode_params();
}
double* CPart(const ModalStructure& s, std::vector<double>& th) {
  return th.data() + s.num_mode_params() + s.nz() * s.m;
}

// Continuous poles with C in real modal coordinates (a complex pole with
// im > 0 owns two columns, for the block [-s w; -w -s]; a real pole one) ->
// block structure, mode parameters, and C in block coordinates. Complex
// poles become pair blocks; real poles are paired by magnitude (a leftover one
// stays a real mode).
void SetModes(const std::vector<std::complex<double>>& poles, const MatrixXd& Cm, double sigma_min,
              ModalStructure* s, std::vector<double>* modes, MatrixXd* Cb) {
  struct Item {
    std::complex<double> lam;
    int col;
  };
  std::vector<Item> complex_poles, real_poles;
  int col = 0;
  for (const auto& lam : poles) {
    (lam.imag() > 0 ? complex_poles : real_poles).push_back({lam, col});
    col += lam.imag() > 0 ? 2 : 1;
  }
  std::sort(real_poles.begin(), real_poles.end(), [](const Item& a, const Item& b) {
    return a.lam.real() > b.lam.real();
  });  // slowest first
  s->blocks.clear();
  modes->clear();
  const int p = static_cast<int>(Cm.rows());
  std::vector<Eigen::VectorXd> cols;
  for (const Item& it : complex_poles) {
    // Modal w = diag(1, 1/w) z for the block [-s 1; -w^2 -s]: C_block = C_modal diag(1, 1/w).
    double a, b;
    PairParameters(it.lam.real(), it.lam.real(), it.lam.imag(), sigma_min, &a, &b);
    s->blocks.push_back(2);
    modes->push_back(a);
    modes->push_back(b);
    cols.push_back(Cm.col(it.col));
    cols.push_back(Cm.col(it.col + 1) / it.lam.imag());
  }
  for (size_t i = 0; i + 1 < real_poles.size(); i += 2) {
    const double l1 = real_poles[i].lam.real(), l2 = real_poles[i + 1].lam.real();
    double a, b;
    PairParameters(l1, l2, 0.0, sigma_min, &a, &b);
    s->blocks.push_back(2);
    modes->push_back(a);
    modes->push_back(b);
    // Block [-s 1; d^2 -s] = V diag(l1, l2) V^-1, V = [1 1; d -d]: C_block = C_modal V^-1.
    const double d = std::max(0.5 * (l1 - l2), 1e-6 * std::max(1.0, std::fabs(l1)));
    const Eigen::VectorXd c1 = Cm.col(real_poles[i].col), c2 = Cm.col(real_poles[i + 1].col);
    cols.push_back(0.5 * (c1 + c2));
    cols.push_back((c1 - c2) / (2.0 * d));
  }
  if (real_poles.size() % 2 == 1) {
    const Item& it = real_poles.back();
    s->blocks.push_back(1);
    modes->push_back(std::log(std::max(-it.lam.real() - sigma_min, 1e-9)));
    cols.push_back(Cm.col(it.col));
  }
  Cb->resize(p, static_cast<int>(cols.size()));
  for (size_t j = 0; j < cols.size(); ++j) Cb->col(static_cast<int>(j)) = cols[j];
}

// Output form of a fitted model: pairs with complex poles as [-s w; -w -s],
// pairs with distinct real poles as two real modes, each block scaled so that its
// rows of B and columns of C have equal norms, blocks sorted by natural frequency.
void CanonicalForm(const ModalStructure& s, MatrixXd* A, MatrixXd* B, MatrixXd* C) {
  struct Blk {
    MatrixXd A, B, C;
    double wn;
  };
  std::vector<Blk> out;
  int row = 0;
  for (int n : s.blocks) {
    const MatrixXd Ab = A->block(row, row, n, n), Bb = B->middleRows(row, n),
                   Cb = C->middleCols(row, n);
    row += n;
    if (n == 1) {
      out.push_back({Ab, Bb, Cb, std::fabs(Ab(0, 0))});
      continue;
    }
    const double sig = -Ab(0, 0), q = -Ab(1, 0);
    const double tiny = 1e-10 * std::max(1.0, sig * sig);
    if (q > tiny) {
      const double w = std::sqrt(q);
      MatrixXd Am(2, 2);
      Am << -sig, w, -w, -sig;
      MatrixXd Bm = Bb, Cm = Cb;
      Bm.row(1) /= w;
      Cm.col(1) *= w;
      out.push_back({Am, Bm, Cm, std::hypot(sig, w)});
    } else if (q < -tiny) {
      const double d = std::sqrt(-q);
      MatrixXd V(2, 2);
      V << 1, 1, d, -d;
      const MatrixXd Bm = V.inverse() * Bb, Cm = Cb * V;
      for (int k = 0; k < 2; ++k) {
        MatrixXd Ak(1, 1);
        Ak << -sig + (k == 0 ? d : -d);
        out.push_back({Ak, Bm.row(k), Cm.col(k), std::fabs(Ak(0, 0))});
      }
    } else {
      out.push_back({Ab, Bb, Cb, sig});
    }
  }
  std::stable_sort(out.begin(), out.end(), [](const Blk& a, const Blk& b) { return a.wn < b.wn; });
  const int nz = static_cast<int>(A->rows());
  A->setZero(nz, nz);
  row = 0;
  for (Blk& b : out) {
    const int n = static_cast<int>(b.A.rows());
    const double nb = b.B.norm(), nc = b.C.norm();
    const double alpha = (nb > 0 && nc > 0) ? std::sqrt(nc / nb) : 1.0;
    A->block(row, row, n, n) = b.A;
    B->middleRows(row, n) = alpha * b.B;
    C->middleCols(row, n) = b.C / alpha;
    row += n;
  }
}

MatrixXd SimOut(const ModalStructure& s, const std::vector<double>& theta, const VectorXd& x0,
                const SegData& d, bool with_input) {
  std::vector<double> y(d.T * s.p);
  SimulateModal(s, theta.data(), x0.data(), d.plan, with_input ? d.u.data() : d.zero_u.data(), d.T,
                y.data());
  MatrixXd out(d.T, s.p);
  for (int k = 0; k < d.T; ++k) {
    for (int a = 0; a < s.p; ++a) out(k, a) = y[k * s.p + a];
  }
  return out;
}

// The criterion vector of a simulation.
VectorXd CritOut(const ModalStructure& s, const std::vector<double>& theta, const VectorXd& x0,
                 const SegData& d, bool with_input) {
  std::vector<double> y(d.T * s.p);
  SimulateModal(s, theta.data(), x0.data(), d.plan, with_input ? d.u.data() : d.zero_u.data(), d.T,
                y.data());
  VectorXd c(d.Rows(s.p));
  d.Criterion(y.data(), s.p, c.data());
  return c;
}

// B and every x0 by least squares for fixed modes and C (unit_dc off).
void SolveBAndX0(const ModalStructure& s, std::vector<double>* theta,
                 const std::vector<SegData>& segs, std::vector<VectorXd>* x0) {
  const int nz = s.nz(), m = s.m, p = s.p, nx = s.x0_size();
  const int nseg = static_cast<int>(segs.size());
  int rows = 0;
  for (const SegData& d : segs) rows += d.Rows(p);
  // Columns: B, then D (feedthrough), then every segment's x0; all linear in the output.
  const int nb = nz * m + s.num_d_params();
  MatrixXd X = MatrixXd::Zero(rows, nb + nseg * nx);
  VectorXd r(rows);
  std::vector<double> th = *theta;
  double* B = BPart(s, th);
  double* D = th.data() + s.d_index();
  auto coef = [&](int j) -> double& { return j < nz * m ? B[j] : D[j - nz * m]; };
  auto clear = [&]() {
    for (int j = 0; j < nb; ++j) coef(j) = 0.0;
  };
  int row0 = 0;
  for (int i = 0; i < nseg; ++i) {
    const SegData& d = segs[i];
    const int n = d.Rows(p);
    for (int j = 0; j < nb; ++j) {
      clear();
      coef(j) = 1.0;
      X.block(row0, j, n, 1) = CritOut(s, th, VectorXd::Zero(nx), d, true);
    }
    clear();
    for (int j = 0; j < nx; ++j)
      X.block(row0, nb + i * nx + j, n, 1) = CritOut(s, th, VectorXd::Unit(nx, j), d, false);
    r.segment(row0, n) = Eigen::Map<const VectorXd>(d.target.data(), n);
    row0 += n;
  }
  const VectorXd sol = X.colPivHouseholderQr().solve(r);
  double* Bt = BPart(s, *theta);
  for (int j = 0; j < nz * m; ++j) Bt[j] = sol(j);
  for (int j = nz * m; j < nb; ++j) (*theta)[s.d_index() + j - nz * m] = sol(j);
  x0->assign(nseg, VectorXd());
  for (int i = 0; i < nseg; ++i) (*x0)[i] = sol.segment(nb + i * nx, nx);
}

// C (and p0, b) by least squares for fixed modes, B and z0.
void SolveC(const ModalStructure& s, std::vector<double>* theta, const std::vector<SegData>& segs,
            std::vector<VectorXd>* x0) {
  const int nz = s.nz(), p = s.p, nseg = static_cast<int>(segs.size());
  // States (velocity) or integrated states (position): the model with C = I.
  ModalStructure sz = s;
  sz.p = nz;
  sz.unit_dc = false;
  sz.offset = false;
  sz.feedthrough = false;
  // The feedthrough's share of the outputs (fixed here): the model with B = 0, C = 0.
  std::vector<double> thd(s.num_params(), 0.0);
  std::copy(theta->begin(), theta->begin() + s.num_mode_params(), thd.begin());
  std::copy(theta->begin() + s.d_index(), theta->end(), thd.begin() + s.d_index());
  ModalStructure sd = s;
  sd.unit_dc = false;
  std::vector<double> thz(sz.num_params());
  std::copy(theta->begin(), theta->begin() + s.num_mode_params() + nz * s.m, thz.begin());
  double* Cz = CPart(sz, thz);
  for (int i = 0; i < nz; ++i) Cz[i * nz + i] = 1.0;
  int rows = 0;
  for (const SegData& d : segs) rows += d.T;
  const int per_seg = (s.position ? 1 : 0) + (s.offset ? 1 : 0);
  MatrixXd Z = MatrixXd::Zero(rows, nz + per_seg * nseg);
  MatrixXd Y(rows, p);
  int row0 = 0;
  for (int i = 0; i < nseg; ++i) {
    const SegData& d = segs[i];
    VectorXd xz = VectorXd::Zero(sz.x0_size());
    xz.tail(nz) = (*x0)[i].tail(nz);
    Z.block(row0, 0, d.T, nz) = SimOut(sz, thz, xz, d, true);
    int col = nz + i * per_seg;
    if (s.position) Z.block(row0, col++, d.T, 1).setOnes();
    if (s.offset) {
      for (int k = 0; k < d.T; ++k) Z(row0 + k, col) = s.position ? d.seg->t[k] - d.seg->t[0] : 1.0;
    }
    for (int k = 0; k < d.T; ++k) {
      for (int a = 0; a < p; ++a) Y(row0 + k, a) = d.y[k * p + a];
    }
    if (s.feedthrough)
      Y.middleRows(row0, d.T) -= SimOut(sd, thd, VectorXd::Zero(s.x0_size()), d, true);
    if (d.increments) {
      // Criterion rows (y_k+1 - y_k) / h_k; the last row of the segment is unused (zero).
      for (int k = 0; k + 1 < d.T; ++k) {
        Z.row(row0 + k) = (Z.row(row0 + k + 1) - Z.row(row0 + k)) * d.inv_h[k];
        Y.row(row0 + k) = (Y.row(row0 + k + 1) - Y.row(row0 + k)) * d.inv_h[k];
      }
      Z.row(row0 + d.T - 1).setZero();
      Y.row(row0 + d.T - 1).setZero();
    }
    row0 += d.T;
  }
  const MatrixXd sol = Z.colPivHouseholderQr().solve(Y);  // (nz + per_seg nseg) x p
  double* C = CPart(s, *theta);
  for (int a = 0; a < p; ++a) {
    for (int j = 0; j < nz; ++j) C[a * nz + j] = sol(j, a);
  }
  for (int i = 0; i < nseg; ++i) {
    int col = nz + i * per_seg;
    if (s.position) (*x0)[i].head(p) = sol.row(col++).transpose();
    if (s.offset) (*x0)[i].segment(s.offset_index(), p) = sol.row(col).transpose();
  }
}

struct SegmentCost {
  const ModalStructure* s;
  const SegData* d;
  template <typename T>
  bool operator()(T const* const* params, T* residuals) const {
    thread_local std::vector<T> y;  // reused: no allocation per evaluation
    y.resize(d->T * s->p);
    SimulateModal(*s, params[0], params[1], d->plan, d->u.data(), d->T, y.data());
    d->Criterion(y.data(), s->p, residuals);
    bool finite = true;
    for (size_t i = 0; i < d->target.size(); ++i) {
      residuals[i] -= T(d->target[i]);
      finite = finite && std::isfinite(modal_internal::ceres_scalar(residuals[i]));
    }
    return finite;  // a non-finite point is an unsuccessful step for Ceres, not an error
  }
};

// Poles of the subspace model of `order`, continuous time, and C in modal coordinates.
bool SubspaceInit(const SubspaceData& sub, const Dataset& data, int order, double sigma_min,
                  std::vector<std::complex<double>>* poles, MatrixXd* C) {
  const int p = data.p, s = sub.horizon;
  if (!sub.ok || order > sub.U.cols() || order > (s - 1) * p) return false;
  const MatrixXd Gam =
      sub.U.leftCols(order) * sub.singular_values.head(order).cwiseSqrt().asDiagonal();
  const MatrixXd Cd = Gam.topRows(p);
  const MatrixXd Ad =
      Gam.topRows((s - 1) * p).completeOrthogonalDecomposition().solve(Gam.bottomRows((s - 1) * p));
  Eigen::EigenSolver<MatrixXd> es(Ad);
  if (es.info() != Eigen::Success) return false;
  const Eigen::VectorXcd mu = es.eigenvalues();
  const Eigen::MatrixXcd V = es.eigenvectors();
  const double h = sub.h;
  // Real modal coordinates: [Re v, Im v] per pair (Im mu > 0), v per real mode.
  MatrixXd Tm(order, order);
  std::vector<std::complex<double>> lam;
  std::vector<std::complex<double>> muv;
  int col = 0;
  std::vector<int> order_idx(order);
  std::iota(order_idx.begin(), order_idx.end(), 0);
  std::sort(order_idx.begin(), order_idx.end(),
            [&](int a, int b) { return std::abs(mu[a]) > std::abs(mu[b]); });
  const double tol = 1e-9;
  for (int idx : order_idx) {
    const std::complex<double> z = mu[idx];
    if (z.imag() < -tol) continue;
    if (z.imag() > tol) {
      if (col + 2 > order) return false;
      Tm.col(col) = V.col(idx).real();
      Tm.col(col + 1) = V.col(idx).imag();
      col += 2;
    } else {
      if (col + 1 > order) return false;
      Tm.col(col) = V.col(idx).real();
      col += 1;
    }
    // Continuous pole: log(mu)/h, reflected into the stable half-plane.
    double r = std::abs(z);
    double sig = -std::log(std::max(r, 1e-300)) / h;
    const double floor = std::max(2.0 * sigma_min, 0.01 / h);
    if (!(sig > floor)) sig = std::max(std::fabs(sig), floor);
    const double w = z.imag() > tol ? std::arg(z) / h : 0.0;
    lam.push_back({-sig, w});
    muv.push_back(z);
  }
  if (col != order) return false;
  if (std::fabs(Tm.determinant()) < 1e-300) return false;
  MatrixXd Cm = Cd * Tm;
  // Position data: C_d = C M(phi1(lambda h)) per mode, so C = C_d M(1/phi1).
  if (data.position) {
    int row = 0;
    for (const auto& l : lam) {
      const std::complex<double> x = l * h;
      const std::complex<double> phi1 =
          std::abs(x) < 1e-8 ? std::complex<double>(1.0) : (std::exp(x) - 1.0) / x;
      const std::complex<double> g = 1.0 / phi1;
      if (l.imag() > 0) {
        // z -> g z as a real 2x2 map on (re, im): [gr -gi; gi gr].
        for (int a = 0; a < p; ++a) {
          const double c1 = Cm(a, row), c2 = Cm(a, row + 1);
          Cm(a, row) = c1 * g.real() + c2 * g.imag();
          Cm(a, row + 1) = -c1 * g.imag() + c2 * g.real();
        }
        row += 2;
      } else {
        Cm.col(row) *= g.real();
        row += 1;
      }
    }
  }
  *poles = lam;
  *C = Cm;
  return true;
}

// Fallback: damped pairs (and one real pole for odd orders) with natural
// frequencies log-spaced over the resolvable band.
void FallbackPoles(const Dataset& data, int order, std::vector<std::complex<double>>* poles) {
  double dur = 0.0;
  int n = 0;
  for (const Segment& s : data.segments) {
    if (s.validation) continue;
    dur += s.t[s.samples() - 1] - s.t[0];
    ++n;
  }
  dur /= std::max(n, 1);
  const double lo = 2.0 * M_PI / std::max(dur, 1e-9),
               hi = 0.2 * M_PI / std::max(data.median_step, 1e-12);
  const int pairs = order / 2;
  poles->clear();
  for (int j = 0; j < pairs; ++j) {
    const double wn = pairs == 1 ? std::sqrt(lo * hi) : lo * std::pow(hi / lo, (j + 0.5) / pairs);
    poles->push_back(std::polar(wn, M_PI - std::acos(0.5)));
  }
  if (order % 2) poles->push_back({-std::sqrt(lo * hi), 0.0});
}

// One initial point of the output-error fit: the structure, theta and every
// segment's initial state after the linear least-squares refinement.
struct Start {
  std::string name;
  ModalStructure s;
  std::vector<double> theta;
  std::vector<VectorXd> x0;
  double cost = 0.0;  // after its short Ceres run
};

// Poles and C in modal coordinates -> a start: modes, then B, C and the initial
// states by alternating linear least squares (the DC projection applied last).
Start MakeStart(const std::string& name, const std::vector<std::complex<double>>& poles,
                const MatrixXd& Cm, const ModalStructure& base, bool unit_dc,
                const std::vector<SegData>& segs) {
  Start st;
  st.name = name;
  st.s = base;
  st.s.unit_dc = false;
  std::vector<double> modes;
  MatrixXd Cb;
  SetModes(poles, Cm, base.sigma_min, &st.s, &modes, &Cb);
  const int nz = st.s.nz();
  st.theta.assign(st.s.num_params(), 0.0);
  std::copy(modes.begin(), modes.end(), st.theta.begin());
  double* C = CPart(st.s, st.theta);
  for (int a = 0; a < st.s.p; ++a) {
    for (int j = 0; j < nz; ++j) C[a * nz + j] = Cb(a, j);
  }
  if (Cb.isZero()) {
    for (int j = 0; j < nz; ++j) C[(j % st.s.p) * nz + j] = 1.0;
  }
  for (int round = 0; round < 4; ++round) {
    SolveBAndX0(st.s, &st.theta, segs, &st.x0);
    SolveC(st.s, &st.theta, segs, &st.x0);
  }
  SolveBAndX0(st.s, &st.theta, segs, &st.x0);
  st.s.unit_dc = unit_dc;
  if (unit_dc) {
    // Start from the projected C and refresh B and x0 for it (the model applies
    // the projection for the new B itself).
    std::vector<double> Cp(st.s.p * nz);
    EffectiveC(st.s, st.theta.data(), Cp.data());
    std::copy(Cp.begin(), Cp.end(), CPart(st.s, st.theta));
    ModalStructure free = st.s;
    free.unit_dc = false;
    SolveBAndX0(free, &st.theta, segs, &st.x0);
  }
  return st;
}

// Ceres Levenberg-Marquardt from the start's current point (updated in place).
// Bounds: a in [ln 1e-6, ln(5 / h)] (a time constant below a fifth of a step
// is indistinguishable from a direct feedthrough); for pairs q + e^{2a} = e^b
// with b <= ln((0.99 pi / h)^2 + (5 / h)^2), so complex poles stay below Nyquist.
bool SolveStart(Start* st, const std::vector<SegData>& segs, double median_step,
                const FitOptions& opt, int max_iterations, ceres::Solver::Summary* summary,
                std::string* why) {
  ceres::Problem problem;
  for (size_t i = 0; i < segs.size(); ++i) {
    auto* cost =
        new ceres::DynamicAutoDiffCostFunction<SegmentCost, 10>(new SegmentCost{&st->s, &segs[i]});
    cost->AddParameterBlock(static_cast<int>(st->theta.size()));
    cost->AddParameterBlock(st->s.x0_size());
    cost->SetNumResiduals(segs[i].Rows(st->s.p));
    problem.AddResidualBlock(cost, nullptr, {st->theta.data(), st->x0[i].data()});
  }
  const double h = std::max(median_step, 1e-12);
  const double a_lo = std::log(1e-6), a_hi = std::log(5.0 / h);
  const double b_lo = std::log(1e-12),
               b_hi = std::log(std::pow(0.99 * M_PI / h, 2) + std::pow(5.0 / h, 2));
  int par = 0;
  for (int b : st->s.blocks) {
    st->theta[par] = std::clamp(st->theta[par], a_lo, a_hi);
    problem.SetParameterLowerBound(st->theta.data(), par, a_lo);
    problem.SetParameterUpperBound(st->theta.data(), par, a_hi);
    if (b == 2) {
      st->theta[par + 1] = std::clamp(st->theta[par + 1], b_lo, b_hi);
      problem.SetParameterLowerBound(st->theta.data(), par + 1, b_lo);
      problem.SetParameterUpperBound(st->theta.data(), par + 1, b_hi);
    }
    par += b;
  }
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  so.max_num_iterations = max_iterations;
  so.num_threads = opt.threads;
  so.function_tolerance = opt.function_tolerance;
  so.parameter_tolerance = 1e-10;
  so.gradient_tolerance = 1e-14;
  so.logging_type = ceres::SILENT;
  std::string invalid;
  if (!so.IsValid(&invalid)) {
    *why = "invalid solver options: " + invalid;
    return false;
  }
  ceres::Solve(so, &problem, summary);
  st->cost = summary->final_cost;
  return true;
}

// Poles scaled in natural frequency, alternately by `up` and 1 / `up` (the
// damping ratio kept): a perturbed initial point.
std::vector<std::complex<double>> Perturbed(const std::vector<std::complex<double>>& poles,
                                            double up) {
  std::vector<std::complex<double>> out = poles;
  for (size_t i = 0; i < out.size(); ++i) out[i] *= i % 2 == 0 ? up : 1.0 / up;
  return out;
}

}  // namespace

SubspaceData Moesp(const Dataset& data, int horizon) {
  SubspaceData out;
  out.horizon = horizon;
  out.h = data.median_step;
  const int m = data.m, p = data.p, s = horizon;
  std::vector<MatrixXd> us, ys;
  int cols = 0;
  for (const Segment& seg : data.segments) {
    if (seg.validation) continue;
    MatrixXd u, y;
    InitSignals(seg, data.position, &u, &y);
    const int N = static_cast<int>(u.rows());
    if (N < 2 * s + 1) continue;
    cols += N - 2 * s + 1;
    us.push_back(u);
    ys.push_back(y);
  }
  const int rows = 2 * s * m + 2 * s * p;
  out.columns = cols;
  if (cols < rows) {
    out.why = "too few samples for a subspace initialisation with " + std::to_string(s) +
              " block rows (" + std::to_string(cols) + " Hankel columns, need " +
              std::to_string(rows) + ")";
    return out;
  }
  // W^T (cols x rows): per column j, [u_f; u_p; y_p; y_f] with u_p = u_j..u_j+s-1, u_f =
  // u_j+s..u_j+2s-1.
  MatrixXd Wt(cols, rows);
  int c = 0;
  for (size_t i = 0; i < us.size(); ++i) {
    const MatrixXd& u = us[i];
    const MatrixXd& y = ys[i];
    const int N = static_cast<int>(u.rows());
    for (int j = 0; j + 2 * s <= N; ++j, ++c) {
      int r = 0;
      for (int k = 0; k < s; ++k, r += m) Wt.block(c, r, 1, m) = u.row(j + s + k);
      for (int k = 0; k < s; ++k, r += m) Wt.block(c, r, 1, m) = u.row(j + k);
      for (int k = 0; k < s; ++k, r += p) Wt.block(c, r, 1, p) = y.row(j + k);
      for (int k = 0; k < s; ++k, r += p) Wt.block(c, r, 1, p) = y.row(j + s + k);
    }
  }
  // W = L Q with L = R^T from the QR factorisation of W^T.
  const Eigen::HouseholderQR<MatrixXd> qr(Wt);
  const MatrixXd R = qr.matrixQR().topRows(rows).triangularView<Eigen::Upper>();
  const MatrixXd L = R.transpose();
  const int r1 = s * m, r2 = s * (m + p), r3 = s * p;
  const MatrixXd L32 = L.block(r1 + r2, r1, r3, r2);
  const Eigen::JacobiSVD<MatrixXd> svd(L32, Eigen::ComputeFullU);
  out.singular_values = svd.singularValues();
  out.U = svd.matrixU();
  out.ok = true;
  return out;
}

bool FitModel(const Dataset& data, const SubspaceData& sub, const FitOptions& opt, FitResult* out,
              std::string* why) {
  const auto t_start = std::chrono::steady_clock::now();
  *out = FitResult();
  const std::vector<SegData> segs = Prepare(data, opt.increments);
  ModalStructure s;
  s.m = data.m;
  s.p = data.p;
  s.position = data.position;
  s.unit_dc = false;
  s.offset = opt.offset;
  s.feedthrough = opt.feedthrough;
  s.sigma_min = opt.sigma_min;
  // Too few samples for the order: demand 5 scalar residuals per free parameter.
  int residuals = 0;
  for (const SegData& d : segs) residuals += d.Rows(data.p);
  {
    ModalStructure probe = s;
    probe.blocks.assign(opt.order, 1);
    probe.unit_dc = opt.unit_dc;
    probe.offset = opt.offset;
    const int k =
        probe.num_params() - probe.gauge() + static_cast<int>(segs.size()) * probe.x0_size();
    if (residuals < 5 * k) {
      std::ostringstream os;
      os << "too few samples for order " << opt.order << ": " << residuals
         << " scalar measurements (" << data.Samples(false) << " samples x " << data.p
         << " outputs in " << segs.size() << " estimation segments) for " << k
         << " free parameters (model and initial states); need at least " << 5 * k
         << " (5 per parameter)";
      *why = os.str();
      return false;
    }
  }
  // Initial points: the subspace estimate of this order; the subspace estimate
  // of order - 1 extended by a real pole with a time constant of one step (what
  // a short dead time looks like); the subspace poles perturbed in frequency
  // (x 1.5, / 1.5 alternately); generic poles when the subspace step is unavailable.
  std::vector<std::complex<double>> poles;
  MatrixXd Cm;
  std::vector<Start> starts;
  const double h = std::max(data.median_step, 1e-12);
  if (SubspaceInit(sub, data, opt.order, opt.sigma_min, &poles, &Cm)) {
    starts.push_back(MakeStart("PO-MOESP", poles, Cm, s, opt.unit_dc, segs));
    std::vector<std::complex<double>> lower;
    MatrixXd Cl;
    if (opt.starts >= 2 && opt.order >= 2 &&
        SubspaceInit(sub, data, opt.order - 1, opt.sigma_min, &lower, &Cl)) {
      lower.push_back({-1.0 / h, 0.0});
      MatrixXd Ce(Cl.rows(), Cl.cols() + 1);
      Ce << Cl, MatrixXd::Zero(Cl.rows(), 1);
      starts.push_back(
          MakeStart("PO-MOESP order " + std::to_string(opt.order - 1) + " + a real pole at -1/h",
                    lower, Ce, s, opt.unit_dc, segs));
    }
    for (int k = static_cast<int>(starts.size()); k < opt.starts; ++k) {
      const double up = k % 2 == 0 ? 1.5 : 1.0 / 1.5;
      starts.push_back(MakeStart(std::string("PO-MOESP poles perturbed (x ") +
                                     (k % 2 == 0 ? "1.5" : "1/1.5") + " alternately)",
                                 Perturbed(poles, up), Cm, s, opt.unit_dc, segs));
    }
  } else {
    FallbackPoles(data, opt.order, &poles);
    Cm = MatrixXd::Zero(data.p, opt.order);
    starts.push_back(
        MakeStart("fallback poles (subspace step unavailable: " +
                      (sub.ok ? std::string("order too high for the horizon") : sub.why) + ")",
                  poles, Cm, s, opt.unit_dc, segs));
    for (int k = 1; k < opt.starts; ++k) {
      starts.push_back(MakeStart("fallback poles perturbed",
                                 Perturbed(poles, k % 2 == 0 ? 1.5 : 1.0 / 1.5), Cm, s, opt.unit_dc,
                                 segs));
    }
  }
  // With several starts each is fitted (to the end, or for start_iterations and
  // then only the best continues); the lowest cost wins, ties to the earlier
  // start. Everything is sequential: the result is deterministic.
  std::vector<Eigen::MatrixXd> A0(starts.size()), B0(starts.size()), C0(starts.size());
  for (size_t k = 0; k < starts.size(); ++k)
    ModalToMatrices(starts[k].s, starts[k].theta.data(), &A0[k], &B0[k], &C0[k]);
  int best = 0, short_iterations = 0;
  double initial_cost = 0.0;
  // start_iterations 0: every start runs to the end, the lowest final cost wins.
  const bool full = opt.start_iterations <= 0;
  std::vector<ceres::Solver::Summary> summaries(starts.size());
  if (starts.size() > 1) {
    const int short_run =
        full ? opt.max_iterations : std::min(opt.start_iterations, opt.max_iterations);
    std::vector<double> initial(starts.size());
    for (size_t k = 0; k < starts.size(); ++k) {
      ceres::Solver::Summary& sk = summaries[k];
      bool finite = std::all_of(starts[k].theta.begin(), starts[k].theta.end(),
                                [](double v) { return std::isfinite(v); });
      for (const VectorXd& x : starts[k].x0) finite = finite && x.allFinite();
      if (!finite) {
        // The least squares of this start gave non-finite values (a degenerate
        // initial model): it is reported and skipped.
        initial[k] = std::numeric_limits<double>::infinity();
        starts[k].cost = std::numeric_limits<double>::infinity();
        starts[k].name += " (failed: non-finite initial model)";
        out->start_names.push_back(starts[k].name);
        out->start_costs.push_back(starts[k].cost);
        if (k == 0) best = -1;
        continue;
      }
      if (best < 0) best = static_cast<int>(k);
      if (!SolveStart(&starts[k], segs, h, opt, short_run, &sk, why)) return false;
      initial[k] = sk.initial_cost;
      // A start whose cost cannot be evaluated (Ceres FAILURE) is never continued.
      if (!sk.IsSolutionUsable() || !std::isfinite(starts[k].cost) || starts[k].cost < 0) {
        starts[k].cost = std::numeric_limits<double>::infinity();
        starts[k].name += " (failed: " + sk.message + ")";
      }
      if (starts[k].cost < starts[best].cost) best = static_cast<int>(k);
      out->start_names.push_back(starts[k].name);
      out->start_costs.push_back(starts[k].cost);
      if (static_cast<int>(k) == best)
        short_iterations = static_cast<int>(sk.iterations.size()) - 1;
    }
    if (best < 0) best = 0;
    initial_cost = initial[best];
  }
  Start& st = starts[best];
  out->A0 = A0[best], out->B0 = B0[best], out->C0 = C0[best];
  ceres::Solver::Summary summary;
  if (full && starts.size() > 1 && std::isfinite(st.cost)) {
    summary = summaries[best];
    short_iterations = 0;
  } else if (!SolveStart(&st, segs, h, opt, opt.max_iterations, &summary, why)) {
    return false;
  }
  out->initial_cost = starts.size() > 1 ? initial_cost : summary.initial_cost;
  out->starts = static_cast<int>(starts.size());
  out->iterations = short_iterations + static_cast<int>(summary.iterations.size()) - 1;
  out->init_method = st.name;
  out->final_cost = summary.final_cost;
  out->converged = summary.termination_type == ceres::CONVERGENCE;
  out->status = out->converged                                      ? FitStatus::kConverged
                : summary.termination_type == ceres::NO_CONVERGENCE ? FitStatus::kIterationLimit
                                                                    : FitStatus::kFailed;
  out->termination = summary.message;
  out->ceres_brief = summary.BriefReport();
  out->ceres_full = summary.FullReport();
  out->structure = st.s;
  out->theta = st.theta;
  out->residuals = residuals;
  out->free_parameters =
      st.s.num_params() - st.s.gauge() + static_cast<int>(segs.size()) * st.s.x0_size();

  MatrixXd A, B, C;
  ModalToMatrices(st.s, st.theta.data(), &A, &B, &C, &out->D);
  CanonicalForm(st.s, &A, &B, &C);
  out->A = A;
  out->B = B;
  out->C = C;
  out->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  return true;
}

}  // namespace safeqp::ident
