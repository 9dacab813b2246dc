// Model verification (identification/safeqp/ident/verify.h) against closed forms:
//   - first-order lag v' = (u - v)/tau: C A^-1 e^{At} B = -e^{-t/tau}, so the
//     peak-to-peak gain and the H-infinity norm are both tau; P = I gives the
//     gain tau in the xi -> 0 limit;
//   - second-order oscillator G = wn^2 / (s^2 + 2 zeta wn s + wn^2): the map
//     v*' -> v - v* is H(s) = (G(s) - 1)/s = -(s + 2 sigma) / ((s + sigma)^2 + wd^2),
//     h(t) = -M e^{-sigma t} cos(wd t - phi); its L1 norm sums in closed form over
//     the half-periods between zero crossings (a geometric series), and |H(iw)|^2
//     is maximised at w^2 = -a + sqrt(wn^4 + 2 a wn^2), a = 4 zeta^2 wn^2;
//   - the Lyapunov solver by its residual on non-normal matrices;
//   - the Crazyflie model of SPEC section 4 by an independent brute-force
//     frequency sweep and a fine trapezoidal integration.
#include <Eigen/Dense>
#include <catch2/catch.hpp>
#include <cmath>
#include <string>
#include <unsupported/Eigen/MatrixFunctions>

#include "safeqp/core/actuation.h"
#include "safeqp/ident/verify.h"

namespace {

using Eigen::MatrixXd;
using safeqp::ident::VerifyLinearModel;
using safeqp::ident::VerifyReport;

struct Oscillator {
  MatrixXd A, B, C;
  double l1, hinf, w_peak;
};

Oscillator MakeOscillator(double wn, double zeta) {
  Oscillator o;
  o.A.resize(2, 2);
  o.A << 0, 1, -wn * wn, -2 * zeta * wn;
  o.B.resize(2, 1);
  o.B << 0, wn * wn;
  o.C.resize(1, 2);
  o.C << 1, 0;
  const double s = zeta * wn, w = wn * std::sqrt(1 - zeta * zeta);
  const double M = std::sqrt(1 + s * s / (w * w)), phi = std::atan(s / w);
  const double t0 = (M_PI / 2 + phi) / w, q = std::exp(-s * M_PI / w);
  o.l1 = M / (s * s + w * w) *
         (w * std::exp(-s * t0) + w * std::sin(phi) + s * std::cos(phi) +
          w * std::exp(-s * t0) * (1 + q) / (1 - q));
  const double a = 4 * zeta * zeta * wn * wn, W = wn * wn;
  const double x = std::max(0.0, -a + std::sqrt(W * W + 2 * a * W));
  o.hinf = std::sqrt((x + a) / ((W - x) * (W - x) + a * x));
  o.w_peak = std::sqrt(x);
  return o;
}

}  // namespace

TEST_CASE("verify: first-order lag has peak-to-peak gain and H-infinity norm tau", "[ident]") {
  for (const double tau : {0.05, 0.3, 2.0}) {
    MatrixXd A(1, 1), B(1, 1), C(1, 1);
    A << -1 / tau;
    B << 1 / tau;
    C << 1;
    const VerifyReport r = VerifyLinearModel(A, B, C);
    CHECK(r.hurwitz);
    CHECK(r.stability_margin == Approx(-1 / tau));
    REQUIRE(r.poles.size() == 1);
    CHECK(r.poles[0].damping == Approx(1.0));
    CHECK(r.poles[0].natural_frequency == Approx(1 / tau));
    CHECK(r.dc_residual == Approx(0).margin(1e-14));
    CHECK(r.passes());
    CHECK(r.peak_to_peak.converged);
    CHECK(r.peak_to_peak.value == Approx(tau).epsilon(1e-8));
    CHECK(r.peak_to_peak.error_estimate < 1e-7 * tau);
    CHECK(r.hinf.value == Approx(tau).epsilon(1e-9));
    CHECK(r.hinf.frequency == Approx(0).margin(1e-6 / tau));
    CHECK(r.hinf.certified);
    // P = I: Q = 2/tau, |B^T P| = 1/tau, |C A^-1| = tau: gain (xi -> 0) = tau.
    REQUIRE(r.paper.valid);
    CHECK(r.paper.lambda_min_Q == Approx(2 / tau));
    CHECK(r.paper.gain_xi0 == Approx(tau));
    CHECK(r.paper.xi == Approx(1 / tau));
    CHECK(r.paper.gain == Approx(2 * tau));
    CHECK(r.paper.transient_c == Approx(tau));
    CHECK(r.paper.transient_rate == Approx(0.5 / tau));
  }
}

TEST_CASE("verify: decoupled lags have gains set by the slowest axis", "[ident]") {
  MatrixXd A = MatrixXd::Zero(2, 2), B = MatrixXd::Zero(2, 2), C = MatrixXd::Identity(2, 2);
  A.diagonal() << -1 / 0.2, -1 / 0.7;
  B.diagonal() << 1 / 0.2, 1 / 0.7;
  const VerifyReport r = VerifyLinearModel(A, B, C);
  CHECK(r.peak_to_peak.value == Approx(0.7).epsilon(1e-8));
  CHECK(r.hinf.value == Approx(0.7).epsilon(1e-9));
}

TEST_CASE("verify: second-order oscillator matches its closed forms", "[ident]") {
  for (const auto& [wn, zeta] : {std::pair<double, double>{3.0, 0.2}, {2.0, 0.05}, {5.0, 0.7}}) {
    const Oscillator o = MakeOscillator(wn, zeta);
    const VerifyReport r = VerifyLinearModel(o.A, o.B, o.C);
    INFO("wn " << wn << " zeta " << zeta);
    CHECK(r.hurwitz);
    REQUIRE(r.poles.size() == 1);
    CHECK(r.poles[0].natural_frequency == Approx(wn));
    CHECK(r.poles[0].damping == Approx(zeta));
    CHECK(r.dc_residual == Approx(0).margin(1e-12));
    CHECK(r.peak_to_peak.converged);
    CHECK(r.peak_to_peak.value == Approx(o.l1).epsilon(1e-8));  // the requested accuracy
    CHECK(std::fabs(r.peak_to_peak.value - o.l1) <= r.peak_to_peak.error_estimate + 1e-12);
    CHECK(r.hinf.value == Approx(o.hinf).epsilon(1e-9));
    CHECK(r.hinf.frequency == Approx(o.w_peak).epsilon(1e-4));
    CHECK(r.hinf.certified);
    // For one input the peak-to-peak gain is the exact induced L-inf gain, so
    // H-inf <= peak-to-peak <= any valid Lyapunov bound.
    CHECK(r.hinf.value <= r.peak_to_peak.value);
    REQUIRE(r.lyapunov.valid);
    CHECK(r.peak_to_peak.value <= r.lyapunov.gain_xi0 * (1 + 1e-9));
    // Companion form: A + A^T = [0, 1 - wn^2; 1 - wn^2, -4 zeta wn] is indefinite
    // unless wn = 1, so the paper's P = I does not apply and the Lyapunov P is used.
    CHECK_FALSE(r.paper.valid);
    CHECK(&r.headline() == &r.lyapunov);
  }
}

TEST_CASE("verify: Lyapunov solver satisfies A^T P + P A = -Q", "[ident]") {
  MatrixXd A(3, 3);
  A << -1, 10, 0, 0, -2, 5, 0.01, 0, -3;  // non-normal, Hurwitz
  REQUIRE(A.eigenvalues().real().maxCoeff() < 0);
  const MatrixXd Q = MatrixXd::Identity(3, 3);
  const MatrixXd P = safeqp::ident::SolveLyapunov(A, Q);
  CHECK((A.transpose() * P + P * A + Q).cwiseAbs().maxCoeff() < 1e-10 * P.norm());
  CHECK((P - P.transpose()).norm() == Approx(0).margin(1e-12));
  CHECK(Eigen::SelfAdjointEigenSolver<MatrixXd>(P).eigenvalues().minCoeff() > 0);
  MatrixXd A2(2, 2);
  A2 << -1, 10, 0, -1;  // A + A^T indefinite
  MatrixXd B2(2, 2), C2(2, 2);
  B2 << 1, 0, 0, 1;
  C2 = -A2;  // C A^-1 B = -I
  const VerifyReport r = VerifyLinearModel(A2, B2, C2);
  CHECK_FALSE(r.paper.valid);
  CHECK(r.lyapunov.valid);
  CHECK(r.dc_residual == Approx(0).margin(1e-12));
  CHECK(r.passes());
}

TEST_CASE("verify: unstable and DC-gain-failing models are reported, not refused", "[ident]") {
  MatrixXd A(1, 1), B(1, 1), C(1, 1);
  A << 0.5;
  B << 1;
  C << 1;
  VerifyReport r = VerifyLinearModel(A, B, C);
  CHECK_FALSE(r.hurwitz);
  CHECK(r.stability_margin == Approx(0.5));
  CHECK_FALSE(r.passes());
  CHECK_THAT(safeqp::ident::VerifyText(r), Catch::Matchers::Contains("NOT Hurwitz"));
  A << -2;
  B << 1;  // DC gain 0.5
  r = VerifyLinearModel(A, B, C);
  CHECK(r.hurwitz);
  CHECK(r.dc_residual == Approx(0.5));
  CHECK_FALSE(r.dc_ok);
  CHECK_FALSE(r.passes());
}

TEST_CASE("verify: Crazyflie model against a brute-force sweep and integration", "[ident]") {
  MatrixXd A, B, C;
  safeqp::CrazyflieModel(&A, &B, &C);
  const VerifyReport r = VerifyLinearModel(A, B, C);
  CHECK(r.passes());
  CHECK(r.stability_margin == Approx(-1.58));
  REQUIRE(r.poles.size() == 4);
  CHECK(r.poles[0].re == Approx(-1.58));
  CHECK(r.poles[0].im == Approx(2.92));
  CHECK(r.dc_residual == Approx(safeqp::DcGainResidual(A, B, C)));
  CHECK(r.dc_residual > 1e-4);
  CHECK(r.dc_residual < 5e-3);
  // Block-diagonal oscillatory blocks: A + A^T = 2 diag(Re), so the paper's P = I applies.
  REQUIRE(r.paper.valid);
  CHECK(r.paper.lambda_min_Q == Approx(2 * 1.58));
  CHECK(&r.headline() == &r.paper);

  const MatrixXd Cz = C * A.inverse();
  // Independent H-inf: dense sweep of sigma_max over [0, 50] rad/s.
  double brute = 0.0;
  for (int i = 0; i <= 100000; ++i) {
    const double w = 50.0 * i / 100000;
    Eigen::MatrixXcd S = -A.cast<std::complex<double>>();
    S.diagonal().array() += std::complex<double>(0, w);
    const Eigen::MatrixXcd H =
        Cz.cast<std::complex<double>>() * S.inverse() * B.cast<std::complex<double>>();
    brute = std::max(brute, Eigen::JacobiSVD<Eigen::MatrixXcd>(H).singularValues()(0));
  }
  CHECK(r.hinf.value >= brute * (1 - 1e-12));
  CHECK(r.hinf.value == Approx(brute).epsilon(1e-6));
  // Independent L1: trapezoid with step 1e-4 s on [0, 30] s (tail e^{-47} negligible).
  const double h = 1e-4;
  const MatrixXd step = (A * h).exp();
  MatrixXd E = MatrixXd::Identity(8, 8);
  double l1 = 0.0, prev = Eigen::JacobiSVD<MatrixXd>(Cz * B).singularValues()(0);
  for (int k = 1; k <= 300000; ++k) {
    E = E * step;
    const double f = Eigen::JacobiSVD<MatrixXd>(Cz * E * B).singularValues()(0);
    l1 += 0.5 * h * (prev + f);
    prev = f;
  }
  CHECK(r.peak_to_peak.value == Approx(l1).epsilon(1e-6));
  CHECK(r.hinf.value <= r.peak_to_peak.value);
  CHECK(r.peak_to_peak.value < r.paper.gain);
}
