#include "safeqp/ident/verify.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <limits>
#include <queue>
#include <sstream>
#include <unsupported/Eigen/MatrixFunctions>

#include "safeqp/core/problem.h"
#include "safeqp/ident/json.h"

namespace safeqp::ident {

namespace {

using Eigen::MatrixXcd;
using Eigen::MatrixXd;
using Eigen::VectorXcd;
using Eigen::VectorXd;

double SigmaMax(const MatrixXd& m) {
  if (m.size() == 0) return 0.0;
  if (m.size() == 1) return std::fabs(m(0, 0));
  return Eigen::JacobiSVD<MatrixXd>(m).singularValues()(0);
}

double SigmaMax(const MatrixXcd& m) {
  if (m.size() == 0) return 0.0;
  if (m.size() == 1) return std::abs(m(0, 0));
  return Eigen::JacobiSVD<MatrixXcd>(m).singularValues()(0);
}

// QUADPACK qk15: Kronrod nodes (abscissae >= 0, descending) and weights, and the
// weights of the embedded 7-point Gauss rule (on the odd-indexed nodes).
constexpr double kXgk[8] = {
    0.991455371120812639206854697526329, 0.949107912342758524526189684047851,
    0.864864423359769072789712788640926, 0.741531185599394439863864773280788,
    0.586087235467691130294144845693013, 0.405845151377397166906606412076961,
    0.207784955007898467600689403773245, 0.0};
constexpr double kWgk[8] = {
    0.022935322010529224963732008058970, 0.063092092629978553290700663189204,
    0.104790010322250183839876322541518, 0.140653259715525918745189590510238,
    0.169004726639267902826583426598550, 0.190350578064785409913256402421014,
    0.204432940075298892414161999234649, 0.209482141084727828012999174891714};
constexpr double kWg[4] = {0.129484966168869693270611432679082, 0.279705391489276667901467771423780,
                           0.381830050505118944950369775488975,
                           0.417959183673469387755102040816327};

// The 15 nodes of [-1, 1] in increasing order.
std::vector<double> KronrodNodes() {
  std::vector<double> x;
  for (int i = 0; i < 7; ++i) x.push_back(-kXgk[i]);
  x.push_back(0.0);
  for (int i = 6; i >= 0; --i) x.push_back(kXgk[i]);
  return x;
}

// G7K15 on values f[0..14] at KronrodNodes() mapped to an interval of half-width h.
void Gk15(const double* f, double h, double* k15, double* g7) {
  double k = kWgk[7] * f[7], g = kWg[3] * f[7];
  for (int i = 0; i < 7; ++i) {
    const double pair = f[i] + f[14 - i];
    k += kWgk[i] * pair;
    if (i % 2 == 1) g += kWg[i / 2] * pair;
  }
  *k15 = k * h;
  *g7 = g * h;
}

struct Segment {
  double a, b;  // absolute times
  int panel;    // index of the top-level panel that contains it
  double k15, err;
  bool operator<(const Segment& o) const { return err < o.err; }
};

LyapunovBound MakeBound(const std::string& method, const MatrixXd& P, const MatrixXd& Q,
                        const MatrixXd& B, const MatrixXd& Cz, double xi_fraction) {
  LyapunovBound b;
  b.method = method;
  b.P = P;
  const Eigen::SelfAdjointEigenSolver<MatrixXd> eq(0.5 * (Q + Q.transpose()),
                                                   Eigen::EigenvaluesOnly);
  const Eigen::SelfAdjointEigenSolver<MatrixXd> ep(0.5 * (P + P.transpose()),
                                                   Eigen::EigenvaluesOnly);
  b.lambda_min_Q = eq.eigenvalues()(0);
  b.lambda_min_P = ep.eigenvalues()(0);
  b.lambda_max_P = ep.eigenvalues()(ep.eigenvalues().size() - 1);
  b.norm_BtP = SigmaMax(MatrixXd(B.transpose() * P));
  b.norm_Cz = SigmaMax(Cz);
  const double scale = std::max(1.0, Q.cwiseAbs().maxCoeff());
  if (!(b.lambda_min_Q > 1e-12 * scale)) {
    std::ostringstream os;
    os << "Q is not positive definite (lambda_min(Q) = " << b.lambda_min_Q << ")";
    b.why_invalid = os.str();
    return b;
  }
  if (!(b.lambda_min_P > 0)) {
    b.why_invalid = "P is not positive definite";
    return b;
  }
  b.valid = true;
  b.xi = xi_fraction * b.lambda_min_Q;
  const double root = std::sqrt(b.lambda_max_P / b.lambda_min_P);
  b.transient_c = root * b.norm_Cz;
  b.gain = 2.0 * b.transient_c * b.norm_BtP / (b.lambda_min_Q - b.xi);
  b.gain_xi0 = 2.0 * b.transient_c * b.norm_BtP / b.lambda_min_Q;
  b.transient_rate = b.xi / (2.0 * b.lambda_max_P);
  return b;
}

std::string Fmt(double v, int prec = 4) { return FormatNumber(v, prec); }

Json BoundJson(const LyapunovBound& b) {
  Json j;
  j["method"] = b.method;
  j["valid"] = b.valid;
  if (!b.valid) j["why_invalid"] = b.why_invalid;
  j["lambda_min_Q"] = b.lambda_min_Q;
  j["lambda_min_P"] = b.lambda_min_P;
  j["lambda_max_P"] = b.lambda_max_P;
  j["norm_BtP"] = b.norm_BtP;
  j["norm_Cz"] = b.norm_Cz;
  if (b.valid) {
    j["xi"] = b.xi;
    j["gain"] = b.gain;
    j["gain_xi0"] = b.gain_xi0;
    j["transient_c"] = b.transient_c;
    j["transient_rate"] = b.transient_rate;
  }
  j["P"] = JsonMatrix(b.P);
  return j;
}

void BoundText(const LyapunovBound& b, const std::string& ind, std::ostringstream& os) {
  os << ind << "IOS bound, " << b.method << ":\n";
  if (!b.valid) {
    os << ind << "  not applicable: " << b.why_invalid << "\n";
    return;
  }
  os << ind << "  lambda_min(Q) = " << Fmt(b.lambda_min_Q) << ", lambda(P) in ["
     << Fmt(b.lambda_min_P) << ", " << Fmt(b.lambda_max_P) << "], |B^T P| = " << Fmt(b.norm_BtP)
     << ", |C A^-1| = " << Fmt(b.norm_Cz) << "\n";
  os << ind << "  xi = " << Fmt(b.xi) << " (" << Fmt(b.xi / b.lambda_min_Q, 3)
     << " lambda_min(Q)): gain sup|dv*/dt| -> |v - v*| = " << Fmt(b.gain)
     << " s (xi -> 0: " << Fmt(b.gain_xi0) << " s)\n";
  os << ind << "  transient c exp(-rate t)|zeta(0)|: c = " << Fmt(b.transient_c)
     << ", rate = " << Fmt(b.transient_rate) << " 1/s\n";
}

}  // namespace

MatrixXd SolveLyapunov(const MatrixXd& A, const MatrixXd& Q) {
  const int n = static_cast<int>(A.rows());
  const Eigen::ComplexSchur<MatrixXd> schur(A);
  const MatrixXcd& U = schur.matrixU();
  const MatrixXcd& T = schur.matrixT();
  // A = U T U^H: T^H Y + Y T = -U^H Q U with Y = U^H P U, solved column by column;
  // column j: (T^H + T_jj I) y_j = -f_j - sum_{k<j} T_kj y_k (lower triangular).
  const MatrixXcd F = U.adjoint() * Q.cast<std::complex<double>>() * U;
  MatrixXcd Y = MatrixXcd::Zero(n, n);
  for (int j = 0; j < n; ++j) {
    VectorXcd rhs = -F.col(j);
    for (int k = 0; k < j; ++k) rhs -= T(k, j) * Y.col(k);
    for (int i = 0; i < n; ++i) {
      std::complex<double> s = rhs(i);
      for (int k = 0; k < i; ++k) s -= std::conj(T(k, i)) * Y(k, j);
      Y(i, j) = s / (std::conj(T(i, i)) + T(j, j));
    }
  }
  const MatrixXd P = (U * Y * U.adjoint()).real();
  return 0.5 * (P + P.transpose());
}

std::vector<Pole> PolesOf(const MatrixXd& A) {
  std::vector<Pole> poles;
  if (A.rows() == 0) return poles;
  const VectorXcd ev = A.eigenvalues();
  for (int i = 0; i < ev.size(); ++i) {
    const double re = ev[i].real(), im = ev[i].imag(), mag = std::abs(ev[i]);
    if (im < -1e-12 * std::max(1.0, mag)) continue;  // the conjugate of a listed pole
    Pole p;
    p.re = re;
    p.im = std::fabs(im) <= 1e-12 * std::max(1.0, mag) ? 0.0 : im;
    p.natural_frequency = mag;
    p.damping = mag > 0 ? -re / mag : 1.0;
    poles.push_back(p);
  }
  std::sort(poles.begin(), poles.end(), [](const Pole& a, const Pole& b) {
    if (a.natural_frequency != b.natural_frequency)
      return a.natural_frequency < b.natural_frequency;
    return a.re < b.re;
  });
  return poles;
}

Integral ImpulseL1Norm(const MatrixXd& A, const MatrixXd& N, const MatrixXd& M, double rel_tol) {
  Integral out;
  const int nz = static_cast<int>(A.rows());
  if (nz == 0 || N.size() == 0 || M.size() == 0) {
    out.converged = true;
    return out;
  }
  // |e^{As}| <= sqrt(lmax(P)/lmin(P)) exp(-s / (2 lmax(P))) for A^T P + P A = -I, so
  // int_T^inf |M e^{At} N| dt <= |M e^{AT}| |N| sqrt(lmax/lmin) 2 lmax.
  const MatrixXd P = SolveLyapunov(A, MatrixXd::Identity(nz, nz));
  const Eigen::SelfAdjointEigenSolver<MatrixXd> ep(P, Eigen::EigenvaluesOnly);
  const double lmin = ep.eigenvalues()(0), lmax = ep.eigenvalues()(nz - 1);
  const double tail_factor = SigmaMax(N) * std::sqrt(lmax / lmin) * 2.0 * lmax;
  const std::vector<double> x = KronrodNodes();
  const double abs_floor = std::numeric_limits<double>::min();
  const long kMaxEvaluations = 2000000;

  // Top-level panels [t_k, t_k+1] grow geometrically from the fastest time scale
  // 1/rho(A) (factor 1.25), so slow modes cost O(log) panels; adaptive bisection
  // refines wherever the integrand needs it. left[k] = M e^{A t_k}.
  const double rho = A.eigenvalues().cwiseAbs().maxCoeff();
  std::vector<double> start = {0.0};
  std::vector<MatrixXd> left = {M};
  // Fast path for a well-conditioned eigenbasis A = V diag(lambda) V^-1:
  // M e^{At} N = sum_k R_k e^{lambda_k t}, R_k = (M v_k)(w_k^T N); otherwise
  // M e^{A t_panel} expm(A (t - t_panel)) N.
  const Eigen::EigenSolver<MatrixXd> es(A);
  const Eigen::MatrixXcd V = es.eigenvectors();
  const Eigen::VectorXcd lam = es.eigenvalues();
  const Eigen::JacobiSVD<Eigen::MatrixXcd> vsvd(V);
  const double kappa = vsvd.singularValues()(0) / std::max(vsvd.singularValues()(nz - 1), 1e-300);
  const bool fast = es.info() == Eigen::Success && kappa < 1e6;
  std::vector<Eigen::MatrixXcd> residue;
  if (fast) {
    const Eigen::MatrixXcd W = V.inverse();  // rows w_k^T
    const Eigen::MatrixXcd MV = M.cast<std::complex<double>>() * V,
                           WN = W * N.cast<std::complex<double>>();
    for (int k = 0; k < nz; ++k) residue.push_back(MV.col(k) * WN.row(k));
  }
  auto value = [&](double t, int panel) {
    if (!fast) return SigmaMax(MatrixXd(left[panel] * (A * (t - start[panel])).exp() * N));
    Eigen::MatrixXcd sum = Eigen::MatrixXcd::Zero(M.rows(), N.cols());
    for (int k = 0; k < nz; ++k) sum += residue[k] * std::exp(lam[k] * t);
    return SigmaMax(MatrixXd(sum.real()));
  };
  double f[15];
  // G7K15 on [a, b] inside top-level panel `panel`.
  auto rule = [&](double a, double b, int panel) {
    const double h = 0.5 * (b - a), c = 0.5 * (a + b);
    for (int j = 0; j < 15; ++j) f[j] = value(c + h * x[j], panel);
    out.evaluations += 15;
    Segment s{a, b, panel, 0.0, 0.0};
    double g7;
    Gk15(f, h, &s.k15, &g7);
    s.err = std::fabs(s.k15 - g7);
    return s;
  };
  std::priority_queue<Segment> queue;
  double total = 0.0, total_err = 0.0, tail = 0.0;
  double H = 1.0 / std::max(rho, 1e-12);
  for (int k = 0;; ++k) {
    const Segment s = rule(start[k], start[k] + H, k);
    total += s.k15;
    total_err += s.err;
    queue.push(s);
    start.push_back(start[k] + H);
    left.push_back(left[k] * (A * H).exp());
    tail = SigmaMax(left[k + 1]) * tail_factor;
    out.horizon = start[k + 1];
    if (tail <= 0.1 * rel_tol * total || (total == 0.0 && tail == 0.0)) break;
    if (out.evaluations > kMaxEvaluations / 4 || !std::isfinite(tail)) break;
    H *= 1.25;
  }
  // |K15 - G7| underestimates the error on panels with a kink of |.| (a sign
  // change of a SISO response, a crossing of singular values), so refinement
  // aims at a tenth of the tolerance, and the error reported is the sum over
  // panels of the change when each is bisected once more (the refined total is
  // reported); a check that fails tightens the target and refines again.
  double target = 0.1 * rel_tol;
  double refined = total, check = 0.0;
  for (int pass = 0; pass < 6 && out.evaluations < kMaxEvaluations; ++pass) {
    while (total_err > std::max(target * total, abs_floor) && !queue.empty() &&
           out.evaluations < kMaxEvaluations) {
      const Segment s = queue.top();
      queue.pop();
      total -= s.k15;
      total_err -= s.err;
      const double mid = 0.5 * (s.a + s.b);
      for (const Segment& child : {rule(s.a, mid, s.panel), rule(mid, s.b, s.panel)}) {
        total += child.k15;
        total_err += child.err;
        queue.push(child);
      }
    }
    // Bisect every panel once: the refined total and the check.
    std::priority_queue<Segment> finer;
    refined = 0.0;
    double refined_err = 0.0;
    check = 0.0;
    while (!queue.empty()) {
      const Segment s = queue.top();
      queue.pop();
      const double mid = 0.5 * (s.a + s.b);
      const Segment c1 = rule(s.a, mid, s.panel), c2 = rule(mid, s.b, s.panel);
      check += std::fabs(c1.k15 + c2.k15 - s.k15);  // no cancellation between panels
      for (const Segment& child : {c1, c2}) {
        refined += child.k15;
        refined_err += child.err;
        finer.push(child);
      }
    }
    queue = std::move(finer);
    total = refined;
    total_err = refined_err;
    if (2.0 * check + tail <= rel_tol * std::max(refined, abs_floor) ||
        (refined == 0.0 && tail == 0.0))
      break;
    target *= 0.1;
  }
  out.value = refined;
  // Twice the bisection change: a heuristic margin (a kink can leave a bisected
  // panel with an error similar to its parent's); the tail bound is rigorous.
  out.error_estimate = 2.0 * check + tail;
  out.converged = out.error_estimate <= rel_tol * std::max(refined, abs_floor) ||
                  (refined == 0.0 && out.error_estimate == 0.0);
  return out;
}

HinfNorm HinfNormOf(const MatrixXd& A, const MatrixXd& N, const MatrixXd& M) {
  HinfNorm out;
  const int nz = static_cast<int>(A.rows());
  if (nz == 0 || N.size() == 0 || M.size() == 0) {
    out.certified = true;
    return out;
  }
  const MatrixXcd Ac = A.cast<std::complex<double>>();
  const MatrixXcd Nc = N.cast<std::complex<double>>(), Mc = M.cast<std::complex<double>>();
  auto gain = [&](double w) {
    MatrixXcd S = -Ac;
    S.diagonal().array() += std::complex<double>(0.0, w);
    return SigmaMax(MatrixXcd(Mc * S.partialPivLu().solve(Nc)));
  };
  const VectorXcd ev = A.eigenvalues();
  const double wmin = ev.cwiseAbs().minCoeff(), wmax = ev.cwiseAbs().maxCoeff();
  std::vector<double> grid = {0.0};
  const double lo = std::log10(std::max(wmin, 1e-300) * 1e-4), hi = std::log10(wmax * 1e4);
  const int steps = static_cast<int>(std::ceil((hi - lo) * 50.0));
  for (int i = 0; i <= steps; ++i) grid.push_back(std::pow(10.0, lo + (hi - lo) * i / steps));
  for (int i = 0; i < ev.size(); ++i) {
    grid.push_back(std::fabs(ev[i].imag()));
    grid.push_back(std::abs(ev[i]));
  }

  // Golden-section refinement of a local maximum bracketed by [a, b].
  auto refine = [&](double a, double b, double* w_best, double* g_best) {
    const double r = 0.5 * (std::sqrt(5.0) - 1.0);
    double c = b - r * (b - a), d = a + r * (b - a);
    double fc = gain(c), fd = gain(d);
    for (int it = 0; it < 200 && (b - a) > 1e-12 * std::max(1.0, b); ++it) {
      if (fc >= fd) {
        b = d, d = c, fd = fc;
        c = b - r * (b - a);
        fc = gain(c);
      } else {
        a = c, c = d, fc = fd;
        d = a + r * (b - a);
        fd = gain(d);
      }
    }
    for (const auto& [w, g] :
         {std::pair<double, double>{c, fc}, {d, fd}, {a, gain(a)}, {b, gain(b)}}) {
      if (g > *g_best) *g_best = g, *w_best = w;
    }
  };
  auto search = [&](std::vector<double> pts) {
    std::sort(pts.begin(), pts.end());
    pts.erase(std::unique(pts.begin(), pts.end()), pts.end());
    std::vector<double> g(pts.size());
    for (size_t i = 0; i < pts.size(); ++i) g[i] = gain(pts[i]);
    for (size_t i = 0; i < pts.size(); ++i) {
      if (g[i] > out.value) out.value = g[i], out.frequency = pts[i];
    }
    for (size_t i = 0; i < pts.size(); ++i) {
      const bool left_ok = i == 0 || g[i] >= g[i - 1];
      const bool right_ok = i + 1 == pts.size() || g[i] >= g[i + 1];
      if (!(left_ok && right_ok)) continue;
      const double a = i == 0 ? pts[i] : pts[i - 1];
      const double b = i + 1 == pts.size() ? pts[i] : pts[i + 1];
      if (b > a) refine(a, b, &out.frequency, &out.value);
    }
  };
  search(grid);

  // Hamiltonian test: sigma_max(H(iw)) = gamma for some w iff iw is an eigenvalue of
  // [A, N N^T / gamma; -M^T M / gamma, -A^T]. Imaginary-axis eigenvalues found
  // above (1 + 1e-6) times the current value are new candidate peaks.
  for (int round = 0; round < 10; ++round) {
    const double gamma = out.value * (1.0 + 1e-6);
    if (!(gamma > 0)) break;
    MatrixXd Hm(2 * nz, 2 * nz);
    Hm << A, N * N.transpose() / gamma, -M.transpose() * M / gamma, -A.transpose();
    const VectorXcd hev = Hm.eigenvalues();
    const double scale = Hm.cwiseAbs().maxCoeff();
    std::vector<double> candidates;
    for (int i = 0; i < hev.size(); ++i) {
      if (std::fabs(hev[i].real()) <= 1e-8 * std::max(scale, std::abs(hev[i]))) {
        candidates.push_back(std::fabs(hev[i].imag()));
      }
    }
    if (candidates.empty()) {
      out.certified = true;
      break;
    }
    std::vector<double> pts;
    for (double w : candidates) {
      for (double f : {0.999, 0.9999, 1.0, 1.0001, 1.001}) pts.push_back(w * f);
    }
    const double before = out.value;
    search(pts);
    if (!(out.value > before * (1.0 + 1e-9))) break;  // no better peak: not certifiable here
  }
  return out;
}

VerifyReport VerifyLinearModel(const MatrixXd& A, const MatrixXd& B, const MatrixXd& C,
                               const VerifyOptions& options) {
  VerifyReport r;
  r.states = static_cast<int>(A.rows());
  r.inputs = static_cast<int>(B.cols());
  r.outputs = static_cast<int>(C.rows());
  r.dc_tolerance = options.dc_gain_tolerance;
  r.poles = PolesOf(A);
  r.stability_margin = -std::numeric_limits<double>::infinity();
  for (const Pole& p : r.poles) r.stability_margin = std::max(r.stability_margin, p.re);
  r.hurwitz = !r.poles.empty() && r.stability_margin < 0.0;
  const Eigen::FullPivLU<MatrixXd> lu(A);
  if (A.rows() == 0 || !lu.isInvertible()) {
    r.dc_residual = std::numeric_limits<double>::infinity();
  } else {
    const MatrixXd G = C * lu.solve(B);
    MatrixXd R = G;
    if (R.rows() == R.cols()) R += MatrixXd::Identity(R.rows(), R.cols());
    r.dc_residual = R.rows() == R.cols() ? SigmaMax(R) : std::numeric_limits<double>::infinity();
  }
  r.dc_ok = r.dc_residual <= r.dc_tolerance;
  if (!r.hurwitz) return r;
  const MatrixXd Cz = A.transpose().fullPivLu().solve(C.transpose()).transpose();  // C A^-1
  const int nz = r.states;
  r.paper = MakeBound("paper (P = I, Q = -(A + A^T))", MatrixXd::Identity(nz, nz),
                      -(A + A.transpose()), B, Cz, options.xi_fraction);
  const MatrixXd Pl = SolveLyapunov(A, MatrixXd::Identity(nz, nz));
  r.lyapunov = MakeBound("lyapunov (A^T P + P A = -I, Q = I)", Pl, MatrixXd::Identity(nz, nz), B,
                         Cz, options.xi_fraction);
  r.peak_to_peak = ImpulseL1Norm(A, B, Cz, options.quadrature_rel_tol);
  r.hinf = HinfNormOf(A, B, Cz);
  return r;
}

std::string VerifyText(const VerifyReport& r, const std::string& ind) {
  std::ostringstream os;
  os << ind << "model: " << r.states << " states, " << r.inputs << " inputs, " << r.outputs
     << " outputs\n";
  os << ind << "stability: " << (r.hurwitz ? "Hurwitz" : "NOT Hurwitz")
     << ", margin max Re(lambda) = " << Fmt(r.stability_margin) << " 1/s\n";
  os << ind << "poles (natural frequency wn, damping ratio):\n";
  for (const Pole& p : r.poles) {
    char z[64], buf[160];
    if (p.im > 0) {
      std::snprintf(z, sizeof z, "%.4g +/- %.4gi", p.re, p.im);
    } else {
      std::snprintf(z, sizeof z, "%.4g", p.re);
    }
    std::snprintf(buf, sizeof buf, "%-22s wn %9.4g rad/s  damping %.4g", z, p.natural_frequency,
                  p.damping);
    os << ind << "  " << buf << "\n";
  }
  os << ind << "unit DC gain: |I + C A^-1 B| = " << Fmt(r.dc_residual) << (r.dc_ok ? " <= " : " > ")
     << "tolerance " << Fmt(r.dc_tolerance) << (r.dc_ok ? ": ok" : ": FAILS") << "\n";
  if (r.hurwitz) {
    os << ind
       << "tracking error bound: |v - v*|(t) <= c exp(-rate t) |A z(0) + B v*(0)| + gain "
          "sup|dv*/dt| + |I + C A^-1 B| |v*(t)|\n";
    BoundText(r.paper, ind, os);
    BoundText(r.lyapunov, ind, os);
    os << ind
       << "peak-to-peak gain int_0^inf |C A^-1 e^{At} B| dt = " << Fmt(r.peak_to_peak.value, 8)
       << " s (error <= " << Fmt(r.peak_to_peak.error_estimate, 2) << ", horizon "
       << Fmt(r.peak_to_peak.horizon) << " s, " << r.peak_to_peak.evaluations << " evaluations"
       << (r.peak_to_peak.converged ? "" : ", NOT converged") << ")\n";
    os << ind << "H-infinity norm of C A^-1 (sI - A)^-1 B = " << Fmt(r.hinf.value, 8)
       << " s at w = " << Fmt(r.hinf.frequency) << " rad/s ("
       << (r.hinf.certified ? "certified" : "not certified") << " by the Hamiltonian test)\n";
    const LyapunovBound& h = r.headline();
    if (h.valid && r.peak_to_peak.value > 0) {
      os << ind << "conservatism: Lyapunov gain " << Fmt(h.gain)
         << " s = " << Fmt(h.gain / r.peak_to_peak.value, 3) << " x peak-to-peak, "
         << Fmt(h.gain / std::max(r.hinf.value, 1e-300), 3) << " x H-infinity\n";
    }
  }
  os << ind << "Assumption 1: " << (r.passes() ? "holds" : "FAILS");
  if (!r.hurwitz) os << " (A is not Hurwitz)";
  if (!r.dc_ok) os << " (DC gain is not the identity within tolerance)";
  os << "\n";
  return os.str();
}

Json VerifyReportJson(const VerifyReport& r) {
  Json j;
  j["states"] = r.states;
  j["inputs"] = r.inputs;
  j["outputs"] = r.outputs;
  j["hurwitz"] = r.hurwitz;
  j["stability_margin"] = r.stability_margin;
  Json& poles = j["poles"] = Json::array();
  for (const Pole& p : r.poles) {
    poles.push_back({{"re", p.re},
                     {"im", p.im},
                     {"natural_frequency", p.natural_frequency},
                     {"damping", p.damping}});
  }
  j["dc_residual"] = r.dc_residual;
  j["dc_tolerance"] = r.dc_tolerance;
  j["dc_ok"] = r.dc_ok;
  j["assumption1"] = r.passes();
  if (r.hurwitz) {
    j["ios_bound"] = BoundJson(r.headline());
    j["ios_bound_paper"] = BoundJson(r.paper);
    j["ios_bound_lyapunov"] = BoundJson(r.lyapunov);
    j["peak_to_peak"] = {{"value", r.peak_to_peak.value},
                         {"error_estimate", r.peak_to_peak.error_estimate},
                         {"horizon", r.peak_to_peak.horizon},
                         {"evaluations", r.peak_to_peak.evaluations},
                         {"converged", r.peak_to_peak.converged}};
    j["hinf"] = {
        {"value", r.hinf.value}, {"frequency", r.hinf.frequency}, {"certified", r.hinf.certified}};
  }
  return j;
}

std::string VerifyJson(const VerifyReport& r) { return DumpJson(VerifyReportJson(r)); }

}  // namespace safeqp::ident
