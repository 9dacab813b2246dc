#include "safeqp/ident/delay.h"

#include <cmath>

namespace safeqp::ident {

void PadeDelay(double tau, int order, Eigen::MatrixXd* A, Eigen::MatrixXd* B, Eigen::MatrixXd* C,
               double* D) {
  const int N = order;
  // c_k of the denominator sum_k c_k x^k (x = s tau), by c_k+1 = c_k (N - k) / ((2N - k) (k + 1)).
  std::vector<double> c(N + 1);
  c[0] = 1.0;
  for (int k = 0; k < N; ++k) c[k + 1] = c[k] * (N - k) / ((2.0 * N - k) * (k + 1));
  // Monic in x: den = x^N + sum_k a_k x^k, num = n_N x^N + sum_k n_k x^k.
  std::vector<double> a(N), n(N + 1);
  for (int k = 0; k <= N; ++k) n[k] = c[k] * ((k % 2) ? -1.0 : 1.0) / c[N];
  for (int k = 0; k < N; ++k) a[k] = c[k] / c[N];
  // H(x) = n_N + sum_k (n_k - n_N a_k) x^k / den(x), controllable companion form in x.
  Eigen::MatrixXd Ax = Eigen::MatrixXd::Zero(N, N), Bx = Eigen::MatrixXd::Zero(N, 1);
  for (int i = 0; i + 1 < N; ++i) Ax(i, i + 1) = 1.0;
  for (int k = 0; k < N; ++k) Ax(N - 1, k) = -a[k];
  Bx(N - 1, 0) = 1.0;
  C->resize(1, N);
  for (int k = 0; k < N; ++k) (*C)(0, k) = n[k] - n[N] * a[k];
  *D = n[N];
  // H(s tau): A = Ax / tau, B = Bx / tau.
  *A = Ax / tau;
  *B = Bx / tau;
}

void AppendInputDelays(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& C,
                       const std::vector<double>& tau, int order, Eigen::MatrixXd* A_out,
                       Eigen::MatrixXd* B_out, Eigen::MatrixXd* C_out, const Eigen::MatrixXd& D,
                       Eigen::MatrixXd* D_out) {
  const int nz = static_cast<int>(A.rows()), m = static_cast<int>(B.cols());
  const int p = static_cast<int>(C.rows());
  int nw = 0;
  for (int a = 0; a < m; ++a) nw += tau[a] > 0 ? order : 0;
  // Delay states w (nw), then the model's z.
  Eigen::MatrixXd Aw = Eigen::MatrixXd::Zero(nw, nw), Bw = Eigen::MatrixXd::Zero(nw, m);
  Eigen::MatrixXd Cw = Eigen::MatrixXd::Zero(m, nw), Dw = Eigen::MatrixXd::Identity(m, m);
  int row = 0;
  for (int a = 0; a < m; ++a) {
    if (!(tau[a] > 0)) continue;
    Eigen::MatrixXd Ap, Bp, Cp;
    double Dp;
    PadeDelay(tau[a], order, &Ap, &Bp, &Cp, &Dp);
    Aw.block(row, row, order, order) = Ap;
    Bw.block(row, a, order, 1) = Bp;
    Cw.block(a, row, 1, order) = Cp;
    Dw(a, a) = Dp;
    row += order;
  }
  A_out->setZero(nw + nz, nw + nz);
  A_out->topLeftCorner(nw, nw) = Aw;
  A_out->bottomLeftCorner(nz, nw) = B * Cw;
  A_out->bottomRightCorner(nz, nz) = A;
  B_out->resize(nw + nz, m);
  B_out->topRows(nw) = Bw;
  B_out->bottomRows(nz) = B * Dw;
  C_out->setZero(p, nw + nz);
  C_out->rightCols(nz) = C;
  if (D.size() > 0) {
    C_out->leftCols(nw) = D * Cw;
    if (D_out) *D_out = D * Dw;
  }
}

}  // namespace safeqp::ident
