// Stable block-diagonal parameterisation of z' = A z + B u, v = C z (and
// p' = v for position outputs), with exact per-step zero-order-hold
// discretisation, templated on the scalar so Ceres can differentiate it (Jets).
//
// A = blockdiag(A_1, ..., A_q), each block either
//   pair   A_j = [-s  1; -q  -s],  s = sigma_min + e^a,  q = e^b - e^{2a},
//          eigenvalues -s +/- sqrt(-q): a complex pair -s +/- i sqrt(q) for q > 0,
//          two real poles for q < 0 (the slower one is -sigma_min - e^a +
//          sqrt(e^{2a} - e^b) < -sigma_min), so a pair moves freely between the
//          two kinds during the fit;
//   real   A_j = [-s],  s = sigma_min + e^a.
// Every A in this family is Hurwitz with max Re lambda < -sigma_min.
// Parameter vector theta = [(a_j, b_j) per pair, a_j per real mode |
// B (nz x m, row-major) | C0 (p x nz, row-major) | D (p x m, row-major, only
// with a feedthrough)]. With the unit-DC-gain
// constraint, C is the minimum-norm correction of C0 onto {C : C G = -I},
// G = A^-1 B:  C = C0 - (C0 G + I) (G^T G)^-1 G^T.
//
// Discretisation of one step h per block, input held: Phi = e^{A h},
// G1 = int_0^h e^{A t} dt, G2 = int_0^h int_0^s e^{A t} dt ds, in closed form
// (BlockStepExact: exponentials, sines and cosines of the block's eigenvalues,
// O(1) per block and step for any h), with their analytic derivatives with
// respect to the block parameters (Ceres Jets get them by the chain rule).
// Then z_k+1 = Phi z_k + G1 B u_k, and the position integrates the velocity
// exactly: p_k+1 = p_k + C (G1 z_k + G2 B u_k). Steps equal to within 1e-9 s
// share one discretisation.
#ifndef SAFEQP_IDENT_MODAL_MODEL_H_
#define SAFEQP_IDENT_MODAL_MODEL_H_

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

namespace safeqp::ident {

/// The shape of a modal model. Plain value type.
struct ModalStructure {
  int m = 1, p = 1;
  bool position = false;
  bool unit_dc = false;
  /// A constant velocity offset b per segment (a disturbance, not a mode):
  /// v = C z + b, i.e. p_k+1 = p_k + C int z + b h.
  bool offset = false;
  /// A direct feedthrough D (p x m, after C0 in theta): v = C z + D u, the
  /// input u_k held on [t_k, t_k+1) (positions: p_k+1 = p_k + ... + D u_k h).
  bool feedthrough = false;
  double sigma_min = 1e-3;
  std::vector<int> blocks;  ///< 2 (pair) or 1 (real mode), in state order.
  int nz() const;
  int num_mode_params() const { return nz(); }  ///< (a, b) per pair, a per real mode.
  int num_params() const { return num_mode_params() + nz() * m + p * nz() + num_d_params(); }
  int num_d_params() const { return feedthrough ? p * m : 0; }
  int d_index() const { return num_mode_params() + nz() * m + p * nz(); }
  /// Per-segment entries: [p0 (position only); b (offset only); z0].
  int x0_size() const { return nz() + (position ? p : 0) + (offset ? p : 0); }
  int offset_index() const { return position ? p : 0; }
  int z0_index() const { return offset_index() + (offset ? p : 0); }
  /// Parameters that do not change the input-output behaviour (the modal
  /// realisation is unique up to a scaled rotation per pair and a scaling per
  /// real mode; the DC constraint removes m^2 more).
  int gauge() const;
};

/// Segment time steps grouped: step k uses discretisation step_id[k] of steps.
struct StepPlan {
  std::vector<double> steps;  ///< Distinct step lengths, s.
  std::vector<int> step_id;   ///< T - 1 entries.
};
StepPlan MakeStepPlan(const Eigen::VectorXd& t);

/// Parameters (a, b) of a pair block with poles re1 +/- i im (im > 0), or the
/// two real poles re1 >= re2 (im = 0).
void PairParameters(double re1, double re2, double im, double sigma_min, double* a, double* b);

/// (A, B, C) of theta (C with the DC projection applied when unit_dc), and D
/// (p x m, zero without a feedthrough) when `D` is given.
void ModalToMatrices(const ModalStructure& s, const double* theta, Eigen::MatrixXd* A,
                     Eigen::MatrixXd* B, Eigen::MatrixXd* C, Eigen::MatrixXd* D = nullptr);

/// The exact discretisation of one block for one step, and its derivatives
/// with respect to the block's s and q (ModalStructure, above): X[0] = Phi,
/// X[1] = G1, X[2] = G2 (row-major n x n, n = 1 or 2), ds[k] = dX[k]/ds,
/// dq[k] = dX[k]/dq (zero for a real mode).
struct BlockStep {
  double X[3][4];
  double ds[3][4];
  double dq[3][4];
};

/// Closed forms (modal_model.cc): for a pair A = -s I + N, N = [0 1; -q 0],
/// N^2 = -q I, every function of A is alpha I + beta N with alpha, beta the
/// mean and the divided difference of the scalar function over the eigenvalues
/// -s +/- sqrt(-q); X[k] = h^k phi_k(A h) with phi_0 = exp, phi_k+1(x) =
/// (phi_k(x) - 1/k!) / x. Near-coincident eigenvalues (|q| h^2 <= 1/4) use the
/// Taylor series in N around -s instead of the divided difference. O(1) per
/// block and step, whatever h.
void BlockStepExact(int n, double s, double q, double h, BlockStep* out);

namespace modal_internal {

inline double ceres_scalar(double x) { return x; }
template <typename J>
inline double ceres_scalar(const J& x) {
  return x.a;
}

/// The block matrices of theta: Ab[j] (row-major 2x2 or 1x1).
template <typename T>
void Blocks(const ModalStructure& s, const T* theta, std::vector<std::array<T, 4>>* Ab) {
  using std::exp;
  Ab->resize(s.blocks.size());
  int par = 0;
  for (size_t j = 0; j < s.blocks.size(); ++j) {
    const T ea = exp(theta[par]);
    const T sig = T(s.sigma_min) + ea;
    if (s.blocks[j] == 2) {
      const T q = exp(theta[par + 1]) - ea * ea;
      (*Ab)[j] = {-sig, T(1.0), -q, -sig};
      par += 2;
    } else {
      (*Ab)[j] = {-sig, T(0.0), T(0.0), T(0.0)};
      par += 1;
    }
  }
}

}  // namespace modal_internal

/// The effective C (p x nz, row-major) from theta: C0, or its DC projection.
template <typename T>
void EffectiveC(const ModalStructure& s, const T* theta, T* C) {
  const int nz = s.nz(), m = s.m, p = s.p;
  const T* B = theta + s.num_mode_params();
  const T* C0 = B + nz * m;
  for (int i = 0; i < p * nz; ++i) C[i] = C0[i];
  if (!s.unit_dc) return;
  std::vector<std::array<T, 4>> Ab;
  modal_internal::Blocks(s, theta, &Ab);
  // G = A^-1 B (nz x m), block by block: [-s 1; -q -s]^-1 = [-s -1; q -s] / (s^2 + q).
  std::vector<T> G(nz * m);
  int row = 0;
  for (size_t j = 0; j < s.blocks.size(); ++j) {
    const auto& a = Ab[j];
    if (s.blocks[j] == 2) {
      const T det = a[0] * a[3] - a[1] * a[2];
      for (int c = 0; c < m; ++c) {
        const T b1 = B[row * m + c], b2 = B[(row + 1) * m + c];
        G[row * m + c] = (a[3] * b1 - a[1] * b2) / det;
        G[(row + 1) * m + c] = (-a[2] * b1 + a[0] * b2) / det;
      }
    } else {
      for (int c = 0; c < m; ++c) G[row * m + c] = B[row * m + c] / a[0];
    }
    row += s.blocks[j];
  }
  // M = G^T G (m x m), R = C0 G + I (p x m), X = M^-1 G^T (m x nz) by Gauss-Jordan (M is SPD).
  std::vector<T> M(m * m, T(0.0)), X(m * nz), R(p * m, T(0.0));
  for (int a = 0; a < m; ++a) {
    for (int b = 0; b < m; ++b) {
      for (int k = 0; k < nz; ++k) M[a * m + b] += G[k * m + a] * G[k * m + b];
    }
    for (int k = 0; k < nz; ++k) X[a * nz + k] = G[k * m + a];
  }
  for (int c = 0; c < m; ++c) {
    const T piv = M[c * m + c];
    for (int j = 0; j < m; ++j) M[c * m + j] /= piv;
    for (int k = 0; k < nz; ++k) X[c * nz + k] /= piv;
    for (int r = 0; r < m; ++r) {
      if (r == c) continue;
      const T f = M[r * m + c];
      for (int j = 0; j < m; ++j) M[r * m + j] -= f * M[c * m + j];
      for (int k = 0; k < nz; ++k) X[r * nz + k] -= f * X[c * nz + k];
    }
  }
  for (int i = 0; i < p; ++i) {
    for (int b = 0; b < m; ++b) {
      T acc = T(i == b ? 1.0 : 0.0);
      for (int k = 0; k < nz; ++k) acc += C0[i * nz + k] * G[k * m + b];
      R[i * m + b] = acc;
    }
  }
  for (int i = 0; i < p; ++i) {
    for (int k = 0; k < nz; ++k) {
      T acc = T(0.0);
      for (int b = 0; b < m; ++b) acc += R[i * m + b] * X[b * nz + k];
      C[i * nz + k] -= acc;
    }
  }
}

/// Simulates one segment: y (T x p, row-major) from theta, x0 ([p0;] [b;] z0) and
/// the inputs u (T x m, row-major doubles).
template <typename T>
void SimulateModal(const ModalStructure& s, const T* theta, const T* x0, const StepPlan& plan,
                   const double* u, int T_len, T* y) {
  const int nz = s.nz(), m = s.m, p = s.p;
  const T* B = theta + s.num_mode_params();
  const T* D = s.feedthrough ? theta + s.d_index() : nullptr;
  std::vector<T> C(p * nz);
  EffectiveC(s, theta, C.data());
  const int q = static_cast<int>(s.blocks.size());
  std::vector<std::array<T, 4>> Ab;
  modal_internal::Blocks(s, theta, &Ab);
  // Per distinct step and block: Phi, G1, G2 in closed form (doubles), their
  // dependence on the block's s and q carried to T by the chain rule.
  const int nsteps = static_cast<int>(plan.steps.size());
  // Per-thread buffers: with Jets the per-step tables are megabytes, and a fresh
  // allocation per evaluation costs more in page faults than the simulation.
  thread_local std::vector<std::array<T, 4>> Phi, G1, G2;
  Phi.resize(nsteps * q);
  G1.resize(nsteps * q);
  G2.resize(nsteps * q);
  for (int j = 0; j < q; ++j) {
    const int n = s.blocks[j];
    const T sj = -Ab[j][0];
    const T qj = n == 2 ? -Ab[j][2] : T(0.0);
    const double sv = modal_internal::ceres_scalar(sj), qv = modal_internal::ceres_scalar(qj);
    const T dsj = sj - T(sv), dqj = qj - T(qv);
    for (int i = 0; i < nsteps; ++i) {
      BlockStep bs;
      BlockStepExact(n, sv, qv, plan.steps[i], &bs);
      std::array<T, 4>* out[3] = {&Phi[i * q + j], &G1[i * q + j], &G2[i * q + j]};
      for (int k = 0; k < 3; ++k) {
        for (int e = 0; e < n * n; ++e) {
          (*out[k])[e] = n == 2 ? T(bs.X[k][e]) + bs.ds[k][e] * dsj + bs.dq[k][e] * dqj
                                : T(bs.X[k][e]) + bs.ds[k][e] * dsj;
        }
      }
    }
  }
  std::vector<T> z(nz), bu(nz), w(nz);
  std::vector<T> pos(p, T(0.0));
  const int off = s.z0_index(), boff = s.offset_index();
  for (int a = 0; a < p && s.position; ++a) pos[a] = x0[a];
  for (int i = 0; i < nz; ++i) z[i] = x0[off + i];
  for (int k = 0; k < T_len; ++k) {
    // Output at t_k.
    for (int a = 0; a < p; ++a) {
      if (s.position) {
        y[k * p + a] = pos[a];
      } else {
        T acc = T(0.0);
        for (int i = 0; i < nz; ++i) acc += C[a * nz + i] * z[i];
        if (D) {
          for (int b = 0; b < m; ++b) acc += D[a * m + b] * u[k * m + b];
        }
        y[k * p + a] = s.offset ? acc + x0[boff + a] : acc;
      }
    }
    if (k + 1 == T_len) break;
    const int id = plan.step_id[k];
    const double* uk = u + k * m;
    for (int i = 0; i < nz; ++i) {
      T acc = T(0.0);
      for (int a = 0; a < m; ++a) acc += B[i * m + a] * uk[a];
      bu[i] = acc;
    }
    int row = 0;
    for (int j = 0; j < q; ++j) {
      const int n = s.blocks[j];
      const T* F = Phi[id * q + j].data();
      const T* H1 = G1[id * q + j].data();
      const T* H2 = G2[id * q + j].data();
      T zn[2], wn[2];
      for (int r = 0; r < n; ++r) {
        T a1 = T(0.0), a2 = T(0.0);
        for (int c = 0; c < n; ++c) {
          a1 += F[r * n + c] * z[row + c] + H1[r * n + c] * bu[row + c];
          a2 += H1[r * n + c] * z[row + c] + H2[r * n + c] * bu[row + c];
        }
        zn[r] = a1;
        wn[r] = a2;
      }
      for (int r = 0; r < n; ++r) z[row + r] = zn[r], w[row + r] = wn[r];
      row += n;
    }
    if (s.position) {
      for (int a = 0; a < p; ++a) {
        T acc = s.offset ? x0[boff + a] * T(plan.steps[id]) : T(0.0);
        for (int i = 0; i < nz; ++i) acc += C[a * nz + i] * w[i];
        if (D) {
          for (int b = 0; b < m; ++b) acc += D[a * m + b] * (uk[b] * plan.steps[id]);
        }
        pos[a] += acc;
      }
    }
  }
}

}  // namespace safeqp::ident

#endif  // SAFEQP_IDENT_MODAL_MODEL_H_
