#include "safeqp/ident/modal_model.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <complex>

namespace safeqp::ident {

int ModalStructure::nz() const {
  int n = 0;
  for (int b : blocks) n += b;
  return n;
}

int ModalStructure::gauge() const {
  int g = 0;
  for (int b : blocks) g += b;  // a scaled rotation per pair (2), a scaling per real mode (1)
  return g + (unit_dc ? p * m : 0);
}

StepPlan MakeStepPlan(const Eigen::VectorXd& t) {
  StepPlan plan;
  const int T = static_cast<int>(t.size());
  // Group steps equal to within 1e-9 s: sort the distinct rounded values.
  std::vector<std::pair<long long, double>> keyed;
  for (int k = 0; k + 1 < T; ++k) {
    const double h = t[k + 1] - t[k];
    keyed.push_back({std::llround(h * 1e9), h});
  }
  std::vector<long long> keys;
  for (const auto& kv : keyed) keys.push_back(kv.first);
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  plan.steps.assign(keys.size(), 0.0);
  std::vector<int> count(keys.size(), 0);
  for (const auto& kv : keyed) {
    const int id =
        static_cast<int>(std::lower_bound(keys.begin(), keys.end(), kv.first) - keys.begin());
    plan.step_id.push_back(id);
    plan.steps[id] += kv.second;  // mean of the group
    ++count[id];
  }
  for (size_t i = 0; i < keys.size(); ++i) plan.steps[i] /= count[i];
  return plan;
}

namespace {

// 1 / k!, k <= 40.
struct InvFactorials {
  double v[41];
  InvFactorials() {
    v[0] = 1.0;
    for (int k = 1; k <= 40; ++k) v[k] = v[k - 1] / k;
  }
};
const InvFactorials kInvFact;

// phi_0..phi_3 of z (double or complex): phi_0 = e^z, phi_k+1 = (phi_k - 1/k!) / z.
// |z| < 1.5: Taylor series of phi_3 (Horner, terms to z^25 / 28!, below 1e-25),
// then phi_k = 1/k! + z phi_k+1; else the recurrence, which is well conditioned
// for Re z <= 0 and |z| >= 1.5 (at most a factor 3 lost in phi_3).
template <typename S>
void Phis(S z, S* phi) {
  if (std::abs(z) < 1.5) {
    S acc(kInvFact.v[28]);
    for (int i = 24; i >= 0; --i) acc = acc * z + kInvFact.v[i + 3];
    phi[3] = acc;
    phi[2] = 0.5 + z * phi[3];
    phi[1] = 1.0 + z * phi[2];
    phi[0] = std::exp(z);
    return;
  }
  phi[0] = std::exp(z);
  phi[1] = (phi[0] - 1.0) / z;
  phi[2] = (phi[1] - 1.0) / z;
  phi[3] = (phi[2] - 0.5) / z;
}

// psi_j(-y) = int_0^1 u^j / j! e^{-y u} du = e^{-y} sum_m y^m / (j + m + 1)!,
// j = 0..kPsiMax, y >= 0 (the normalised derivatives phi_1^(j)(-y) / j!).
// y < 40: the positive series for the top index, then the backward recurrence
// psi_j-1 = y psi_j + e^{-y} / j! (positive terms, stable); else the forward
// recurrence psi_j = (psi_j-1 - e^{-y} / j!) / y from psi_0 = (1 - e^{-y}) / y,
// stable for y > 2 j.
constexpr int kPsiMax = 21;
void Psis(double y, double* psi) {
  const double ey = std::exp(-y);
  if (y >= 40.0) {
    psi[0] = -std::expm1(-y) / y;
    for (int j = 1; j <= kPsiMax; ++j) psi[j] = (psi[j - 1] - ey * kInvFact.v[j]) / y;
    return;
  }
  double term = kInvFact.v[kPsiMax + 1], sum = term;
  for (int m = 1; m < 400; ++m) {
    term *= y / (kPsiMax + m + 1);
    sum += term;
    if (term < 1e-18 * sum) break;
  }
  psi[kPsiMax] = ey * sum;
  for (int j = kPsiMax; j >= 1; --j) psi[j - 1] = y * psi[j] + ey * kInvFact.v[j];
}

// For f_k(lambda) = h^k phi_k(lambda h) over the eigenvalues -s +/- r of a pair
// (r^2 = d = -q): alpha = mean, beta = divided difference, ap / bp the same of
// f_k', ad = d alpha / d d, bd = d beta / d d.
struct PairCoef {
  double alpha, beta, ap, bp, ad, bd;
};

}  // namespace

void BlockStepExact(int n, double s, double q, double h, BlockStep* out) {
  *out = BlockStep();
  const double hk[6] = {1.0, h, h * h, h * h * h, h * h * h * h, h * h * h * h * h};
  if (n == 1) {
    double phi[4];
    Phis(-s * h, phi);
    for (int k = 0; k < 3; ++k) {
      out->X[k][0] = hk[k] * phi[k];
      out->ds[k][0] = -hk[k + 1] * (phi[k] - k * phi[k + 1]);
    }
    return;
  }
  const double d = -q, delta = d * h * h;
  PairCoef c[3];
  if (std::fabs(delta) <= 0.25) {
    // Series in N around -s: f(-s I + N) = sum_j f^(j)(-s) N^j / j!, N^2 = d I, with
    // f_k^(j)(-s) / j! = h^(k + j) g_k,j, g_k,j = phi_k^(j)(-s h) / j!:
    // g_0,j = e^{-s h} / j!, g_1,j = psi_j, g_2,j = psi_j - (j + 1) psi_j+1.
    double psi[kPsiMax + 1];
    Psis(s * h, psi);
    const double ey = std::exp(-s * h);
    constexpr int kTerms = 10;  // |delta|^9 / 18! < 1e-21
    for (int k = 0; k < 3; ++k) {
      auto g = [&](int j) {
        if (k == 0) return ey * kInvFact.v[j];
        if (k == 1) return psi[j];
        return psi[j] - (j + 1) * psi[j + 1];
      };
      double a = 0, b = 0, ap = 0, bp = 0, bd = 0, pw = 1.0, prev = 0.0;
      for (int i = 0; i < kTerms; ++i) {
        const double g0 = g(2 * i), g1 = g(2 * i + 1), g2 = g(2 * i + 2);
        a += g0 * pw;
        b += g1 * pw;
        ap += (2 * i + 1) * g1 * pw;
        bp += (2 * i + 2) * g2 * pw;
        if (i >= 1) bd += i * g1 * prev;
        prev = pw;
        pw *= delta;
      }
      c[k].alpha = hk[k] * a;
      c[k].beta = hk[k + 1] * b;
      c[k].ap = hk[k + 1] * ap;
      c[k].bp = hk[k + 2] * bp;
      c[k].ad = 0.5 * c[k].bp;
      c[k].bd = hk[k + 3] * bd;
    }
  } else if (d > 0) {
    // Two real eigenvalues -s +/- r; the slower one as -(s^2 - r^2) / (s + r)
    // (no cancellation: s^2 + q by a fused multiply-add).
    const double r = std::sqrt(d);
    const double lp = -std::fma(s, s, q) / (s + r), lm = -(s + r);
    double pp[4], pm[4];
    Phis(lp * h, pp);
    Phis(lm * h, pm);
    for (int k = 0; k < 3; ++k) {
      const double fp = hk[k] * pp[k], fm = hk[k] * pm[k];
      const double dp = hk[k + 1] * (pp[k] - k * pp[k + 1]),
                   dm = hk[k + 1] * (pm[k] - k * pm[k + 1]);
      c[k].alpha = 0.5 * (fp + fm);
      c[k].beta = (fp - fm) / (2.0 * r);
      c[k].ap = 0.5 * (dp + dm);
      c[k].bp = (dp - dm) / (2.0 * r);
      c[k].ad = 0.5 * c[k].bp;
      c[k].bd = (c[k].ap - c[k].beta) / (2.0 * d);
    }
  } else {
    // A complex pair -s +/- i w: alpha = Re f(-s + i w), beta = Im f(-s + i w) / w.
    const double w = std::sqrt(-d);
    std::complex<double> ph[4];
    Phis(std::complex<double>(-s * h, w * h), ph);
    for (int k = 0; k < 3; ++k) {
      const std::complex<double> f = hk[k] * ph[k],
                                 fd = hk[k + 1] * (ph[k] - double(k) * ph[k + 1]);
      c[k].alpha = f.real();
      c[k].beta = f.imag() / w;
      c[k].ap = fd.real();
      c[k].bp = fd.imag() / w;
      c[k].ad = 0.5 * c[k].bp;
      c[k].bd = (c[k].ap - c[k].beta) / (2.0 * d);
    }
  }
  // X = alpha I + beta N = [alpha beta; -q beta alpha]; d/ds acts on the eigenvalues
  // (-f'); d/dq = -d/dd, and N itself depends on q.
  for (int k = 0; k < 3; ++k) {
    const PairCoef& e = c[k];
    double* X = out->X[k];
    double* S = out->ds[k];
    double* Q = out->dq[k];
    X[0] = e.alpha, X[1] = e.beta, X[2] = -q * e.beta, X[3] = e.alpha;
    S[0] = -e.ap, S[1] = -e.bp, S[2] = q * e.bp, S[3] = -e.ap;
    Q[0] = -e.ad, Q[1] = -e.bd, Q[2] = q * e.bd - e.beta, Q[3] = -e.ad;
  }
}

void ModalToMatrices(const ModalStructure& s, const double* theta, Eigen::MatrixXd* A,
                     Eigen::MatrixXd* B, Eigen::MatrixXd* C, Eigen::MatrixXd* D) {
  const int nz = s.nz(), m = s.m, p = s.p;
  std::vector<std::array<double, 4>> Ab;
  modal_internal::Blocks(s, theta, &Ab);
  A->setZero(nz, nz);
  int row = 0;
  for (size_t j = 0; j < s.blocks.size(); ++j) {
    const int n = s.blocks[j];
    for (int r = 0; r < n; ++r) {
      for (int c = 0; c < n; ++c) (*A)(row + r, row + c) = Ab[j][r * n + c];
    }
    row += n;
  }
  const double* Bp = theta + s.num_mode_params();
  B->resize(nz, m);
  for (int i = 0; i < nz; ++i) {
    for (int j = 0; j < m; ++j) (*B)(i, j) = Bp[i * m + j];
  }
  std::vector<double> Cv(p * nz);
  EffectiveC(s, theta, Cv.data());
  C->resize(p, nz);
  for (int i = 0; i < p; ++i) {
    for (int j = 0; j < nz; ++j) (*C)(i, j) = Cv[i * nz + j];
  }
  if (D) {
    D->setZero(p, m);
    for (int i = 0; i < p && s.feedthrough; ++i) {
      for (int j = 0; j < m; ++j) (*D)(i, j) = theta[s.d_index() + i * m + j];
    }
  }
}

void PairParameters(double re1, double re2, double im, double sigma_min, double* a, double* b) {
  // Pair -s +/- sqrt(-q): complex (im > 0) q = im^2, s = -re1; real q = -((re1 - re2) / 2)^2,
  // s = -(re1 + re2) / 2. With e = s - sigma_min: a = ln e, b = ln(q + e^2).
  const double s = im > 0 ? -re1 : -0.5 * (re1 + re2);
  const double q = im > 0 ? im * im : -0.25 * (re1 - re2) * (re1 - re2);
  const double e = std::max(s - sigma_min, 1e-9);
  *a = std::log(e);
  *b = std::log(std::max(q + e * e, 1e-12 * e * e));
}

}  // namespace safeqp::ident
