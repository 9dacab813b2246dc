// Stable modal parameterisation of z' = A z + B u, v = C z (and p' = v for
// position outputs), with exact per-step zero-order-hold discretisation,
// templated on the scalar so Ceres can differentiate it (Jets).
//
// A = blockdiag(A_1, ..., A_q), each block either
//   complex pair  A_j = [-s  w; -w  -s],  s = sigma_min + exp(a_j), w free,
//                 eigenvalues -s +/- i w;
//   real          A_j = [-s],             s = sigma_min + exp(a_j).
// Every A in this family is Hurwitz with max Re lambda <= -sigma_min.
// Parameter vector theta = [a_j, (w_j) per block | B (nz x m, row-major) |
// C0 (p x nz, row-major)]. With the unit-DC-gain constraint, C is the
// minimum-norm correction of C0 onto {C : C G = -I}, G = A^-1 B:
//   C = C0 - (C0 G + I) (G^T G)^-1 G^T.
//
// Discretisation of one step h with u held: a complex block acts on
// c = z_1 + i z_2 as multiplication by lambda = -s - i w, so with x = lambda h,
//   c(t+h)      = e^x c + h phi1(x) b,                 b = (B u)_1 + i (B u)_2,
//   int_0^h c   = h phi1(x) c + h^2 phi2(x) b,
//   phi1(x) = (e^x - 1)/x,  phi2(x) = (e^x - 1 - x)/x^2  (Taylor series for |x| < 1/2).
// The velocity output is y_k = C z(t_k); the position output integrates it
// exactly: p_k+1 = p_k + C int_0^h z. Steps equal to within 1e-9 s share
// one discretisation.
#ifndef SAFEQP_IDENT_MODAL_MODEL_H_
#define SAFEQP_IDENT_MODAL_MODEL_H_

#include <cmath>
#include <vector>

#include <Eigen/Core>

namespace safeqp::ident {

/// The shape of a modal model. Plain value type.
struct ModalStructure {
  int m = 1, p = 1;
  bool position = false;
  bool unit_dc = false;
  /// A constant velocity offset b per segment (a disturbance, not a mode):
  /// v = C z + b, i.e. p_k+1 = p_k + C int z + b h.
  bool offset = false;
  double sigma_min = 1e-3;
  std::vector<int> blocks;  ///< 2 (complex pair) or 1 (real), in state order.
  int nz() const;
  int num_mode_params() const { return nz(); }  ///< 2 per pair, 1 per real mode.
  int num_params() const { return num_mode_params() + nz() * m + p * nz(); }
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

/// (A, B, C) of theta (C with the DC projection applied when unit_dc).
void ModalToMatrices(const ModalStructure& s, const double* theta, Eigen::MatrixXd* A, Eigen::MatrixXd* B,
                     Eigen::MatrixXd* C);

namespace modal_internal {

template <typename T>
struct Cx {
  T re, im;
};
template <typename T>
inline Cx<T> operator+(const Cx<T>& a, const Cx<T>& b) {
  return {a.re + b.re, a.im + b.im};
}
template <typename T>
inline Cx<T> operator*(const Cx<T>& a, const Cx<T>& b) {
  return {a.re * b.re - a.im * b.im, a.re * b.im + a.im * b.re};
}
template <typename T>
inline Cx<T> Scale(const Cx<T>& a, const T& s) {
  return {a.re * s, a.im * s};
}
template <typename T>
inline Cx<T> Div(const Cx<T>& a, const Cx<T>& b) {
  const T d = b.re * b.re + b.im * b.im;
  return {(a.re * b.re + a.im * b.im) / d, (a.im * b.re - a.re * b.im) / d};
}

inline double ceres_scalar(double x) { return x; }
template <typename J>
inline double ceres_scalar(const J& x) {
  return x.a;
}

/// 1/(k+1)! and 1/(k+2)! for k = 0..17.
struct PhiSeries {
  double c1[18], c2[18];
  PhiSeries() {
    double f = 1.0;  // 1/(k+1)!
    for (int k = 0; k < 18; ++k) {
      f /= (k + 1);
      c1[k] = f;
      c2[k] = f / (k + 2);
    }
  }
};

/// e^x, phi1(x), phi2(x) for complex x.
template <typename T>
void PhiFunctions(const Cx<T>& x, Cx<T>* e, Cx<T>* phi1, Cx<T>* phi2) {
  using std::cos;
  using std::exp;
  using std::sin;
  static const PhiSeries series;
  const T er = exp(x.re);
  *e = {er * cos(x.im), er * sin(x.im)};
  const double xr = ceres_scalar(x.re), xi = ceres_scalar(x.im);
  if (xr * xr + xi * xi < 0.25) {
    // Horner on the Taylor series (|x| < 1/2: truncation error < 1e-21).
    Cx<T> p1{T(series.c1[17]), T(0.0)}, p2{T(series.c2[17]), T(0.0)};
    for (int k = 16; k >= 0; --k) {
      p1 = p1 * x + Cx<T>{T(series.c1[k]), T(0.0)};
      p2 = p2 * x + Cx<T>{T(series.c2[k]), T(0.0)};
    }
    *phi1 = p1;
    *phi2 = p2;
  } else {
    const Cx<T> em1{e->re - T(1.0), e->im};
    *phi1 = Div(em1, x);
    *phi2 = Div(em1 + Cx<T>{-x.re, -x.im}, x * x);
  }
}

}  // namespace modal_internal

/// The effective C (p x nz, row-major) from theta: C0, or its DC projection.
template <typename T>
void EffectiveC(const ModalStructure& s, const T* theta, T* C) {
  using namespace modal_internal;
  const int nz = s.nz(), m = s.m, p = s.p;
  const T* B = theta + s.num_mode_params();
  const T* C0 = B + nz * m;
  for (int i = 0; i < p * nz; ++i) C[i] = C0[i];
  if (!s.unit_dc) return;
  // G = A^-1 B (nz x m): a pair multiplies by 1/lambda, a real mode divides by -s.
  std::vector<T> G(nz * m);
  int row = 0, par = 0;
  for (int bsize : s.blocks) {
    using std::exp;
    const T sig = T(s.sigma_min) + exp(theta[par]);
    if (bsize == 2) {
      const Cx<T> lam{-sig, -theta[par + 1]};
      for (int j = 0; j < m; ++j) {
        const Cx<T> g = Div(Cx<T>{B[row * m + j], B[(row + 1) * m + j]}, lam);
        G[row * m + j] = g.re;
        G[(row + 1) * m + j] = g.im;
      }
      par += 2;
    } else {
      for (int j = 0; j < m; ++j) G[row * m + j] = -B[row * m + j] / sig;
      par += 1;
    }
    row += bsize;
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
  using namespace modal_internal;
  using std::exp;
  const int nz = s.nz(), m = s.m, p = s.p;
  const T* B = theta + s.num_mode_params();
  std::vector<T> C(p * nz);
  EffectiveC(s, theta, C.data());
  const int q = static_cast<int>(s.blocks.size());
  // Per block: lambda; per distinct step and block: e^x, h phi1, h^2 phi2.
  std::vector<Cx<T>> lam(q);
  {
    int par = 0;
    for (int j = 0; j < q; ++j) {
      const T sig = T(s.sigma_min) + exp(theta[par]);
      lam[j] = s.blocks[j] == 2 ? Cx<T>{-sig, -theta[par + 1]} : Cx<T>{-sig, T(0.0)};
      par += s.blocks[j];
    }
  }
  const int nsteps = static_cast<int>(plan.steps.size());
  std::vector<Cx<T>> E(nsteps * q), G1(nsteps * q), G2(nsteps * q);
  for (int i = 0; i < nsteps; ++i) {
    const double h = plan.steps[i];
    for (int j = 0; j < q; ++j) {
      Cx<T> e, f1, f2;
      PhiFunctions(Scale(lam[j], T(h)), &e, &f1, &f2);
      E[i * q + j] = e;
      G1[i * q + j] = Scale(f1, T(h));
      G2[i * q + j] = Scale(f2, T(h * h));
    }
  }
  std::vector<Cx<T>> c(q), b(q);
  std::vector<T> pos(p, T(0.0));
  const int off = s.z0_index(), boff = s.offset_index();
  for (int a = 0; a < p && s.position; ++a) pos[a] = x0[a];
  {
    int row = 0;
    for (int j = 0; j < q; ++j) {
      c[j] = s.blocks[j] == 2 ? Cx<T>{x0[off + row], x0[off + row + 1]} : Cx<T>{x0[off + row], T(0.0)};
      row += s.blocks[j];
    }
  }
  for (int k = 0; k < T_len; ++k) {
    // Output at t_k.
    for (int a = 0; a < p; ++a) {
      if (s.position) {
        y[k * p + a] = pos[a];
      } else {
        T acc = T(0.0);
        int row = 0;
        for (int j = 0; j < q; ++j) {
          acc += C[a * nz + row] * c[j].re;
          if (s.blocks[j] == 2) acc += C[a * nz + row + 1] * c[j].im;
          row += s.blocks[j];
        }
        y[k * p + a] = s.offset ? acc + x0[boff + a] : acc;
      }
    }
    if (k + 1 == T_len) break;
    const int id = plan.step_id[k];
    const double* uk = u + k * m;
    if (s.position && s.offset) {
      for (int a = 0; a < p; ++a) pos[a] += x0[boff + a] * T(plan.steps[id]);
    }
    int row = 0;
    for (int j = 0; j < q; ++j) {
      Cx<T> bj{T(0.0), T(0.0)};
      for (int a = 0; a < m; ++a) {
        bj.re += B[row * m + a] * uk[a];
        if (s.blocks[j] == 2) bj.im += B[(row + 1) * m + a] * uk[a];
      }
      if (s.position) {
        const Cx<T> w = G1[id * q + j] * c[j] + G2[id * q + j] * bj;
        for (int a = 0; a < p; ++a) {
          pos[a] += C[a * nz + row] * w.re;
          if (s.blocks[j] == 2) pos[a] += C[a * nz + row + 1] * w.im;
        }
      }
      c[j] = E[id * q + j] * c[j] + G1[id * q + j] * bj;
      row += s.blocks[j];
    }
  }
}

}  // namespace safeqp::ident

#endif  // SAFEQP_IDENT_MODAL_MODEL_H_
