// Actuation models (core/actuation.h) against independent references:
//   - the closed-form response of a first-order lag with its position integrator,
//   - a fine-step RK4 integration of (p, z) written here (linear models),
//   - the piecewise closed form of a saturated lag (linear ramp at amax, then
//     exponential approach),
//   - the Crazyflie matrices typed in from SPEC section 4 and analysed with Eigen,
//   - the discretised system identified from the opaque model by stepping unit
//     vectors (x_{k+1} = Phi x_k is linear in (z, v*)), which exposes its poles and
//     its DC gain without looking inside the model.
#include <Eigen/Dense>
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <complex>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <unsupported/Eigen/MatrixFunctions>
#include <vector>

#include "safeqp/core/actuation.h"

namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using safeqp::ActuationModel;
using safeqp::ActuationSpec;
using safeqp::ActuationStepper;
using safeqp::Problems;

bool HasProblem(const Problems& ps, const std::string& path, const std::string& fragment = "") {
  for (const auto& p : ps) {
    if (p.path == path && p.message.find(fragment) != std::string::npos) return true;
  }
  return false;
}

std::string Dump(const Problems& ps) {
  std::string s;
  for (const auto& p : ps) s += p.path + ": " + p.message + (p.warning ? " (warning)" : "") + "\n";
  return s;
}

// The Crazyflie model typed in from SPEC section 4 (independent of CrazyflieModel).
void SpecCrazyflie(MatrixXd* A, MatrixXd* B, MatrixXd* C) {
  auto block = [](double a, double b) {
    MatrixXd m(2, 2);
    m << a, b, -b, a;
    return m;
  };
  *A = MatrixXd::Zero(8, 8);
  A->block(0, 0, 2, 2) = block(-1.58, 2.92);
  A->block(2, 2, 2, 2) = block(-2.68, 7.18);
  A->block(4, 4, 2, 2) = block(-2.56, 6.86);
  A->block(6, 6, 2, 2) = block(-2.14, 3.71);
  MatrixXd Bt = MatrixXd::Zero(2, 8);  // B^T = [B11^T B21^T 0 0; 0 0 B32^T B42^T]
  Bt.row(0) << 1.65, 0.65, 1.5, 0.92, 0, 0, 0, 0;
  Bt.row(1) << 0, 0, 0, 0, 1.58, 0.84, 1.51, -2.29;
  *B = Bt.transpose();
  *C = MatrixXd::Zero(2, 8);  // C = [C11 0 C13 0; 0 C22 0 C24]
  C->row(0) << 0.78, -1.98, 0, 0, 2.13, 2.41, 0, 0;
  C->row(1) << 0, 0, -2.2, -2.82, 0, 0, -1.51, -0.99;
}

// One step of a model from (p, z) with v* held; returns (p, z) after it.
void StepOnce(const ActuationStepper& s, VectorXd* p, VectorXd* z, const VectorXd& u) {
  s.Step(p->data(), z->data(), u.data());
}

// The discretised linear system seen from outside: for x = (p, z) and input v*,
// p+ = p + Ppz z + Ppu v*, z+ = Pzz z + Pzu v*, v = Cout z.
struct Identified {
  MatrixXd Ppz, Ppu, Pzz, Pzu, Cout;
};

Identified Identify(const ActuationModel& m, double dt) {
  const int n = m.dim(), nz = m.state_dim();
  const auto st = m.Discretize(dt);
  Identified id;
  id.Ppz.resize(n, nz);
  id.Pzz.resize(nz, nz);
  id.Ppu.resize(n, n);
  id.Pzu.resize(nz, n);
  id.Cout.resize(n, nz);
  for (int j = 0; j < nz; ++j) {
    VectorXd p = VectorXd::Zero(n), z = VectorXd::Unit(nz, j), u = VectorXd::Zero(n);
    VectorXd v(n);
    m.Output(z.data(), u.data(), v.data());
    id.Cout.col(j) = v;
    StepOnce(*st, &p, &z, u);
    id.Ppz.col(j) = p;
    id.Pzz.col(j) = z;
  }
  for (int a = 0; a < n; ++a) {
    VectorXd p = VectorXd::Zero(n), z = VectorXd::Zero(nz), u = VectorXd::Unit(n, a);
    StepOnce(*st, &p, &z, u);
    id.Ppu.col(a) = p;
    id.Pzu.col(a) = z;
  }
  return id;
}

// DC gain of the identified system: steady state z = Pzz z + Pzu u, v = C z.
MatrixXd IdentifiedDcGain(const Identified& id) {
  const int nz = static_cast<int>(id.Pzz.rows());
  return id.Cout * (MatrixXd::Identity(nz, nz) - id.Pzz).fullPivLu().solve(id.Pzu);
}

// Continuous-time poles of the identified system, lambda = log(mu) / dt.
std::vector<std::complex<double>> IdentifiedPoles(const Identified& id, double dt) {
  const Eigen::VectorXcd mu = id.Pzz.eigenvalues();
  std::vector<std::complex<double>> out;
  for (int i = 0; i < mu.size(); ++i) out.push_back(std::log(mu[i]) / dt);
  return out;
}

std::vector<std::complex<double>> SortedPoles(std::vector<std::complex<double>> v) {
  std::sort(v.begin(), v.end(), [](const std::complex<double>& a, const std::complex<double>& b) {
    return a.real() != b.real() ? a.real() < b.real() : a.imag() < b.imag();
  });
  return v;
}

std::vector<std::complex<double>> Poles(const MatrixXd& A) {
  const Eigen::VectorXcd ev = A.eigenvalues();
  return std::vector<std::complex<double>>(ev.data(), ev.data() + ev.size());
}

// Fine classical RK4 of p' = C z, z' = A z + B u over time T with `sub` steps.
void ReferenceLinear(const MatrixXd& A, const MatrixXd& B, const MatrixXd& C, const VectorXd& u,
                     double T, int sub, VectorXd* p, VectorXd* z) {
  const double h = T / sub;
  auto fz = [&](const VectorXd& zz) -> VectorXd { return A * zz + B * u; };
  for (int s = 0; s < sub; ++s) {
    const VectorXd z1 = *z;
    const VectorXd k1 = fz(z1);
    const VectorXd z2 = z1 + 0.5 * h * k1;
    const VectorXd k2 = fz(z2);
    const VectorXd z3 = z1 + 0.5 * h * k2;
    const VectorXd k3 = fz(z3);
    const VectorXd z4 = z1 + h * k3;
    const VectorXd k4 = fz(z4);
    *p += h / 6.0 * C * (z1 + 2.0 * z2 + 2.0 * z3 + z4);
    *z = z1 + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
}

// Closed-form saturated lag on one axis, v' = sat_amax((u - v) / tau),
// u = sat_vmax(v*): with w = sigma (u - v) >= 0, w' = -min(w / tau, amax), i.e.
// a linear ramp at amax while w > tau amax, then w = w1 exp(-(t - t1) / tau).
void SaturatedLagExact(double tau, double vmax, double amax, double v_star, double t, double* p,
                       double* v) {
  const double u = std::clamp(v_star, -vmax, vmax);
  const double sigma = u >= *v ? 1.0 : -1.0;
  const double w0 = sigma * (u - *v);
  const double t1 = w0 > tau * amax ? (w0 - tau * amax) / amax : 0.0;
  const double w1 = std::min(w0, tau * amax);
  double w, integral;  // w(t) and int_0^t w
  if (t <= t1) {
    w = w0 - amax * t;
    integral = w0 * t - 0.5 * amax * t * t;
  } else {
    const double e = std::exp(-(t - t1) / tau);
    w = w1 * e;
    integral = w0 * t1 - 0.5 * amax * t1 * t1 + w1 * tau * (1.0 - e);
  }
  *p += u * t - sigma * integral;
  *v = u - sigma * w;
}

}  // namespace

// ---------------------------------------------------------------------------
// Linear models: exact zero-order-hold discretisation.

TEST_CASE("First-order lag ZOH step matches the closed-form response", "[sim][actuation]") {
  // v' = (u - v) / tau, p' = v:  v(t) = u + (v0 - u) e^{-t/tau},
  // p(t) = p0 + u t + tau (v0 - u) (1 - e^{-t/tau}).
  const double tau = 0.3, u = 1.7, v0 = -0.4, p0 = 0.25;
  auto model = safeqp::MakeFirstOrderModel(VectorXd::Constant(1, tau));
  REQUIRE(model->dim() == 1);
  REQUIRE(model->state_dim() == 1);
  auto exact_v = [&](double t) { return u + (v0 - u) * std::exp(-t / tau); };
  auto exact_p = [&](double t) { return p0 + u * t + tau * (v0 - u) * (1.0 - std::exp(-t / tau)); };

  for (double dt : {1e-3, 0.05, 0.7}) {
    auto st = model->Discretize(dt);
    VectorXd p = VectorXd::Constant(1, p0), z = VectorXd::Constant(1, v0);
    const VectorXd uv = VectorXd::Constant(1, u);
    StepOnce(*st, &p, &z, uv);
    CHECK(z[0] == Approx(exact_v(dt)).margin(1e-14));
    CHECK(p[0] == Approx(exact_p(dt)).margin(1e-14));
    double out = 0.0;
    model->Output(z.data(), uv.data(), &out);
    CHECK(out == z[0]);  // C = I
  }

  // Many steps: 1000 steps of 0.01 s (t = 10 s, p ~ 17 m).
  const double dt = 0.01;
  auto st = model->Discretize(dt);
  VectorXd p = VectorXd::Constant(1, p0), z = VectorXd::Constant(1, v0);
  const VectorXd uv = VectorXd::Constant(1, u);
  double worst_p = 0.0, worst_v = 0.0;
  for (int k = 1; k <= 1000; ++k) {
    StepOnce(*st, &p, &z, uv);
    worst_p = std::max(worst_p, std::fabs(p[0] - exact_p(k * dt)));
    worst_v = std::max(worst_v, std::fabs(z[0] - exact_v(k * dt)));
  }
  CHECK(worst_v < 1e-13);
  CHECK(worst_p < 1e-12);
}

TEST_CASE("First-order lag axes are independent with their own time constants",
          "[sim][actuation]") {
  const VectorXd tau = (VectorXd(3) << 0.1, 0.5, 2.0).finished();
  auto model = safeqp::MakeFirstOrderModel(tau);
  const double dt = 0.02;
  auto st = model->Discretize(dt);
  const VectorXd u = (VectorXd(3) << 1.0, -2.0, 0.5).finished();
  const VectorXd v0 = (VectorXd(3) << 0.0, 0.3, -1.0).finished();
  VectorXd p = VectorXd::Zero(3), z = v0;
  for (int k = 0; k < 250; ++k) StepOnce(*st, &p, &z, u);
  const double t = 250 * dt;
  for (int a = 0; a < 3; ++a) {
    const double e = std::exp(-t / tau[a]);
    CHECK(z[a] == Approx(u[a] + (v0[a] - u[a]) * e).margin(1e-13));
    CHECK(p[a] == Approx(u[a] * t + tau[a] * (v0[a] - u[a]) * (1.0 - e)).margin(1e-12));
  }
}

TEST_CASE("Linear ZOH with complex poles matches a fine RK4 integration", "[sim][actuation]") {
  MatrixXd A(2, 2), B(2, 2), C(2, 2);
  A << -0.5, 2.0, -2.0, -0.5;  // poles -0.5 +- 2i
  B << 1.0, 0.3, 0.2, 1.0;
  C << 1.0, 0.5, -0.4, 1.0;
  REQUIRE(safeqp::ValidateLinear(A, B, C, 2).empty());
  auto model = safeqp::MakeLinearModel(A, B, C);
  CHECK(std::string(model->kind()) == "linear");
  const VectorXd u = (VectorXd(2) << 0.8, -1.3).finished();
  const VectorXd z0 = (VectorXd(2) << 0.2, -0.1).finished();
  const VectorXd p0 = (VectorXd(2) << -1.0, 2.0).finished();

  SECTION("one step") {
    for (double dt : {1e-3, 0.1, 0.9}) {
      auto st = model->Discretize(dt);
      VectorXd p = p0, z = z0;
      StepOnce(*st, &p, &z, u);
      VectorXd pr = p0, zr = z0;
      ReferenceLinear(A, B, C, u, dt, 2000, &pr, &zr);
      CHECK((p - pr).lpNorm<Eigen::Infinity>() < 1e-12);
      CHECK((z - zr).lpNorm<Eigen::Infinity>() < 1e-12);
    }
  }
  SECTION("many steps with a changing input") {
    const double dt = 0.05;
    auto st = model->Discretize(dt);
    VectorXd p = p0, z = z0, pr = p0, zr = z0;
    for (int k = 0; k < 100; ++k) {
      const VectorXd uk = u * std::cos(0.3 * k);
      StepOnce(*st, &p, &z, uk);
      ReferenceLinear(A, B, C, uk, dt, 200, &pr, &zr);
    }
    CHECK((p - pr).lpNorm<Eigen::Infinity>() < 1e-11);
    CHECK((z - zr).lpNorm<Eigen::Infinity>() < 1e-11);
  }
}

TEST_CASE("Crazyflie ZOH (8 states, 2 outputs) matches a fine RK4 integration",
          "[sim][actuation]") {
  MatrixXd A, B, C;
  SpecCrazyflie(&A, &B, &C);
  auto model = safeqp::MakeLinearModel(A, B, C);
  REQUIRE(model->dim() == 2);
  REQUIRE(model->state_dim() == 8);
  const double dt = 0.02;
  auto st = model->Discretize(dt);
  VectorXd p = VectorXd::Zero(2), z = VectorXd::Zero(8), pr = p, zr = z;
  for (int k = 0; k < 50; ++k) {
    const VectorXd uk = (VectorXd(2) << 2.0, -2.0 + 0.1 * k).finished();
    StepOnce(*st, &p, &z, uk);
    ReferenceLinear(A, B, C, uk, dt, 100, &pr, &zr);
  }
  CHECK((p - pr).lpNorm<Eigen::Infinity>() < 1e-11);
  CHECK((z - zr).lpNorm<Eigen::Infinity>() < 1e-11);
}

// ---------------------------------------------------------------------------
// The Crazyflie model and ValidateLinear.

TEST_CASE("CrazyflieModel is the model of SPEC section 4", "[sim][actuation]") {
  MatrixXd A, B, C, As, Bs, Cs;
  safeqp::CrazyflieModel(&A, &B, &C);
  SpecCrazyflie(&As, &Bs, &Cs);
  CHECK(A == As);
  CHECK(B == Bs);
  CHECK(C == Cs);
  CHECK(safeqp::ValidateLinear(A, B, C, 2).empty());
}

TEST_CASE("Crazyflie A is Hurwitz with the poles of its 2x2 blocks", "[sim][actuation]") {
  MatrixXd A, B, C;
  safeqp::CrazyflieModel(&A, &B, &C);
  // [a b; -b a] has eigenvalues a +- b i.
  std::vector<std::complex<double>> expected;
  for (auto ab :
       {std::pair<double, double>{-1.58, 2.92}, {-2.68, 7.18}, {-2.56, 6.86}, {-2.14, 3.71}}) {
    expected.emplace_back(ab.first, ab.second);
    expected.emplace_back(ab.first, -ab.second);
  }
  const auto got = SortedPoles(Poles(A));
  expected = SortedPoles(expected);
  REQUIRE(got.size() == 8);
  for (size_t i = 0; i < 8; ++i) {
    CHECK(got[i].real() < 0.0);
    CHECK(std::abs(got[i] - expected[i]) < 1e-12);
  }
}

TEST_CASE("Crazyflie DC gain residual is of order 1e-3", "[sim][actuation]") {
  MatrixXd A, B, C;
  SpecCrazyflie(&A, &B, &C);
  // Independent: G = C A^{-1} B via the block inverses [a b; -b a]^{-1} =
  // [a -b; b a] / (a^2 + b^2), residual = spectral norm of I + G.
  MatrixXd Ainv = MatrixXd::Zero(8, 8);
  for (int i = 0; i < 4; ++i) {
    const double a = A(2 * i, 2 * i), b = A(2 * i, 2 * i + 1), r = a * a + b * b;
    Ainv(2 * i, 2 * i) = a / r;
    Ainv(2 * i, 2 * i + 1) = -b / r;
    Ainv(2 * i + 1, 2 * i) = b / r;
    Ainv(2 * i + 1, 2 * i + 1) = a / r;
  }
  REQUIRE((A * Ainv - MatrixXd::Identity(8, 8)).norm() < 1e-14);
  const MatrixXd R = MatrixXd::Identity(2, 2) + C * Ainv * B;
  const double expected = std::sqrt((R.transpose() * R).eigenvalues().real().maxCoeff());
  const double got = safeqp::DcGainResidual(A, B, C);
  CHECK(got == Approx(expected).epsilon(1e-10));
  CHECK(got > 1e-4);
  CHECK(got < 5e-3);  // SPEC: "of order 1e-3"; the default dc_gain_tolerance
}

TEST_CASE("DcGainResidual is zero for exact unit DC gain and |g - 1| for a scaled one",
          "[sim][actuation]") {
  MatrixXd A(2, 2), B(2, 2), C = MatrixXd::Identity(2, 2);
  A << -2.0, 0.0, 0.0, -5.0;
  B = -A;  // C A^-1 B = -I
  CHECK(safeqp::DcGainResidual(A, B, C) < 1e-15);
  CHECK(safeqp::DcGainResidual(A, 1.3 * B, C) == Approx(0.3).epsilon(1e-12));
}

TEST_CASE("ValidateLinear reports a non-Hurwitz A with its eigenvalue", "[sim][actuation]") {
  MatrixXd A = MatrixXd::Zero(2, 2), B = MatrixXd::Identity(2, 2), C = MatrixXd::Identity(2, 2);
  A(0, 0) = -1.0;
  A(1, 1) = 0.1;
  const Problems ps = safeqp::ValidateLinear(A, B, C, 2);
  INFO(Dump(ps));
  REQUIRE(ps.size() == 1);
  CHECK(ps[0].path == "A");
  CHECK(!ps[0].warning);
  CHECK(ps[0].message.find("Hurwitz") != std::string::npos);
  CHECK(ps[0].message.find("0.1") != std::string::npos);

  // Complex pair with positive real part, and a pole exactly on the axis.
  MatrixXd Ac(2, 2);
  Ac << 0.25, 3.0, -3.0, 0.25;
  const Problems pc = safeqp::ValidateLinear(Ac, B, C, 2);
  INFO(Dump(pc));
  REQUIRE(pc.size() == 1);
  CHECK(pc[0].message.find("0.25") != std::string::npos);
  CHECK(pc[0].message.find("3i") != std::string::npos);
  MatrixXd A0 = MatrixXd::Zero(2, 2);
  A0(0, 0) = -1.0;
  CHECK(HasProblem(safeqp::ValidateLinear(A0, B, C, 2), "A", "Hurwitz"));
}

TEST_CASE("ValidateLinear reports wrong shapes and non-finite entries", "[sim][actuation]") {
  MatrixXd A, B, C;
  safeqp::CrazyflieModel(&A, &B, &C);
  CHECK(HasProblem(safeqp::ValidateLinear(A.leftCols(7), B, C, 2), "A", "square"));
  CHECK(HasProblem(safeqp::ValidateLinear(MatrixXd(), B, C, 2), "A", "square"));
  CHECK(HasProblem(safeqp::ValidateLinear(A, B.topRows(7), C, 2), "B", "8x2"));
  CHECK(HasProblem(safeqp::ValidateLinear(A, B, C.leftCols(7), 2), "C", "2x8"));
  // Dimension 3 expects B 8x3 and C 3x8.
  const Problems p3 = safeqp::ValidateLinear(A, B, C, 3);
  CHECK(HasProblem(p3, "B", "8x3"));
  CHECK(HasProblem(p3, "C", "3x8"));

  MatrixXd An = A, Bn = B, Cn = C;
  An(3, 3) = std::nan("");
  Bn(0, 0) = std::numeric_limits<double>::infinity();
  Cn(1, 7) = std::nan("");
  CHECK(HasProblem(safeqp::ValidateLinear(An, B, C, 2), "A", "finite"));
  CHECK(HasProblem(safeqp::ValidateLinear(A, Bn, C, 2), "B", "finite"));
  CHECK(HasProblem(safeqp::ValidateLinear(A, B, Cn, 2), "C", "finite"));
  CHECK(safeqp::ValidateLinear(A, B, C, 2).empty());
}

// ---------------------------------------------------------------------------
// SteadyState.

TEST_CASE("Linear SteadyState outputs v0 and is an equilibrium for the implied input",
          "[sim][actuation]") {
  // A non-unit DC gain, 3 states, 2 outputs.
  MatrixXd A(3, 3), B(3, 2), C(2, 3);
  A << -1.0, 2.0, 0.0, -2.0, -1.0, 0.5, 0.0, 0.0, -3.0;
  B << 1.0, 0.0, 0.5, 1.0, 0.0, 2.0;
  C << 1.0, 0.0, 1.0, 0.0, 1.0, -0.5;
  REQUIRE(safeqp::ValidateLinear(A, B, C, 2).empty());
  auto model = safeqp::MakeLinearModel(A, B, C);
  const VectorXd v0 = (VectorXd(2) << 0.7, -1.2).finished();
  VectorXd z(3);
  model->SteadyState(v0.data(), z.data());
  VectorXd v(2);
  model->Output(z.data(), v0.data(), v.data());
  CHECK((v - v0).norm() < 1e-13);
  // The implied constant input: G u = v0 with G = -C A^{-1} B (solved here by
  // Cramer's rule on the 2x2 DC gain).
  const MatrixXd G = -C * A.inverse() * B;
  const double det = G(0, 0) * G(1, 1) - G(0, 1) * G(1, 0);
  const VectorXd u = (VectorXd(2) << (G(1, 1) * v0[0] - G(0, 1) * v0[1]) / det,
                      (G(0, 0) * v0[1] - G(1, 0) * v0[0]) / det)
                         .finished();
  CHECK((A * z + B * u).norm() < 1e-13);
  // Driven by u, the state stays put and the position moves at v0.
  auto st = model->Discretize(0.05);
  VectorXd p = VectorXd::Zero(2), zz = z;
  for (int k = 0; k < 40; ++k) StepOnce(*st, &p, &zz, u);
  CHECK((zz - z).norm() < 1e-12);
  CHECK((p - 40 * 0.05 * v0).norm() < 1e-12);

  VectorXd z_zero(3);
  const VectorXd zero = VectorXd::Zero(2);
  model->SteadyState(zero.data(), z_zero.data());
  CHECK(z_zero.norm() == 0.0);
}

TEST_CASE("Unit-DC-gain SteadyState is held by the input u = v0", "[sim][actuation]") {
  const VectorXd v0 = (VectorXd(2) << 1.5, -0.5).finished();
  SECTION("first_order") {
    auto model = safeqp::MakeFirstOrderModel((VectorXd(2) << 0.2, 0.4).finished());
    VectorXd z(2);
    model->SteadyState(v0.data(), z.data());
    CHECK((z - v0).norm() < 1e-15);
    auto st = model->Discretize(0.01);
    VectorXd p = VectorXd::Zero(2), zz = z;
    for (int k = 0; k < 100; ++k) StepOnce(*st, &p, &zz, v0);
    CHECK((zz - z).norm() < 1e-13);
    CHECK((p - v0).norm() < 1e-12);  // 1 s at v0
  }
  SECTION("crazyflie: the implied input is v0 up to the DC-gain residual") {
    MatrixXd A, B, C;
    safeqp::CrazyflieModel(&A, &B, &C);
    auto model = safeqp::MakeLinearModel(A, B, C);
    VectorXd z(8), v(2);
    model->SteadyState(v0.data(), z.data());
    model->Output(z.data(), v0.data(), v.data());
    CHECK((v - v0).norm() < 1e-13);
    // z' = A z + B v0 is small (not zero): |I + C A^-1 B| = 1.06e-3.
    const double r = safeqp::DcGainResidual(A, B, C);
    CHECK((A * z + B * v0).norm() < 20.0 * r * v0.norm());
    // With the implied input it is exactly an equilibrium.
    const VectorXd u = (-C * A.inverse() * B).inverse() * v0;
    CHECK((u - v0).norm() < 2.0 * r * v0.norm());
    CHECK((A * z + B * u).norm() < 1e-13);
  }
  SECTION("saturated_lag: v0 inside the limits, clamped outside") {
    auto model = safeqp::MakeSaturatedLagModel((VectorXd(2) << 0.2, 0.3).finished(),
                                               (VectorXd(2) << 2.0, 0.4).finished(),
                                               (VectorXd(2) << 5.0, 5.0).finished());
    VectorXd z(2);
    model->SteadyState(v0.data(), z.data());
    CHECK(z[0] == 1.5);
    CHECK(z[1] == -0.4);
    auto st = model->Discretize(0.01);
    VectorXd p = VectorXd::Zero(2), zz = z;
    for (int k = 0; k < 100; ++k) StepOnce(*st, &p, &zz, v0);
    CHECK(zz == z);  // z' = 0 exactly: sat_vmax(v0) = z
  }
  SECTION("ideal") {
    auto model = safeqp::MakeIdealModel(2);
    CHECK(model->state_dim() == 0);
    VectorXd v(2);
    model->Output(nullptr, v0.data(), v.data());
    CHECK(v == v0);
  }
}

// ---------------------------------------------------------------------------
// Saturated lag (RK4).

TEST_CASE("Saturated lag RK4 matches the piecewise closed form", "[sim][actuation]") {
  const double tau = 0.25, vmax = 1.5, amax = 3.0;
  auto model = safeqp::MakeSaturatedLagModel(
      VectorXd::Constant(1, tau), VectorXd::Constant(1, vmax), VectorXd::Constant(1, amax));
  CHECK(std::string(model->kind()) == "saturated_lag");
  struct Case {
    double v0, v_star;
  };
  // Acceleration-saturated ramps (|u - v0| > tau amax = 0.75), a pure exponential,
  // an input beyond vmax, and a descent from above.
  const Case cases[] = {{0.0, 1.2}, {0.0, 5.0}, {1.0, 1.4}, {1.4, -3.0}, {-0.2, -0.6}};
  for (const Case& c : cases) {
    for (double dt : {1e-3, 1e-2}) {
      CAPTURE(c.v0, c.v_star, dt);
      auto st = model->Discretize(dt);
      double p = 0.3, z = c.v0;
      const int steps = static_cast<int>(std::lround(2.0 / dt));
      double worst = 0.0;
      for (int k = 1; k <= steps; ++k) {
        st->Step(&p, &z, &c.v_star);
        double pe = 0.3, ve = c.v0;
        SaturatedLagExact(tau, vmax, amax, c.v_star, k * dt, &pe, &ve);
        worst = std::max({worst, std::fabs(p - pe), std::fabs(z - ve)});
      }
      // Smooth phases are integrated to ~(dt/tau)^4; the one step containing the
      // switch from the ramp to the exponential (a kink in the right-hand side)
      // loses order and dominates: the error measured here scales like dt^3.
      CHECK(worst < 2.0 * dt * dt * dt);
    }
  }
}

TEST_CASE("Saturated lag RK4 is fourth order where no limit switches", "[sim][actuation]") {
  // Unsaturated acceleration (|u - v| < tau amax throughout): a linear lag whose
  // exact solution is known; the error of RK4 falls 16x per halving of dt.
  const double tau = 0.2, u = 0.9, v0 = 0.3;
  auto model = safeqp::MakeSaturatedLagModel(VectorXd::Constant(1, tau), VectorXd::Constant(1, 2.0),
                                             VectorXd::Constant(1, 100.0));
  std::vector<double> err;
  for (double dt : {0.1, 0.05, 0.025, 0.0125}) {
    auto st = model->Discretize(dt);
    double p = 0.0, z = v0;
    const int steps = static_cast<int>(std::lround(1.0 / dt));
    for (int k = 0; k < steps; ++k) st->Step(&p, &z, &u);
    const double e = std::exp(-1.0 / tau);
    err.push_back(std::hypot(z - (u + (v0 - u) * e), p - (u + tau * (v0 - u) * (1.0 - e))));
  }
  for (size_t i = 1; i < err.size(); ++i) {
    CAPTURE(i, err[i - 1], err[i]);
    CHECK(err[i - 1] / err[i] > 13.0);
    CHECK(err[i - 1] / err[i] < 21.0);
  }
}

TEST_CASE("Saturated lag respects vmax and amax", "[sim][actuation]") {
  const double tau = 0.2, vmax = 1.0, amax = 4.0;
  auto model = safeqp::MakeSaturatedLagModel(
      VectorXd::Constant(2, tau), VectorXd::Constant(2, vmax), VectorXd::Constant(2, amax));
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> cmd(-5.0, 5.0);
  for (double dt : {1e-3, 1e-2, 0.1}) {
    CAPTURE(dt);
    auto st = model->Discretize(dt);
    double p[2] = {0.0, 0.0}, z[2] = {0.0, 0.5};
    double worst_v = 0.0, worst_a = 0.0;
    double vs[2] = {0.0, 0.0};
    std::uniform_int_distribution<int> hold(1, 40);
    int next_change = 0;
    for (int k = 0; k < 3000; ++k) {
      // Hold a random command for a random number of steps.
      if (k == next_change) {
        vs[0] = cmd(rng), vs[1] = cmd(rng);
        next_change += hold(rng);
      }
      const double before[2] = {z[0], z[1]};
      st->Step(p, z, vs);
      for (int a = 0; a < 2; ++a) {
        worst_v = std::max(worst_v, std::fabs(z[a]));
        worst_a = std::max(worst_a, std::fabs(z[a] - before[a]) / dt);
      }
    }
    CHECK(worst_v <= vmax * (1.0 + 1e-14));
    CHECK(worst_a <= amax * (1.0 + 1e-12));
    CHECK(worst_a > 0.9 * amax);  // the limit is reached
  }
}

// ---------------------------------------------------------------------------
// ActuationSpec: validation and per-agent uncertainty.

namespace {

ActuationSpec FirstOrderSpec(double tau, int dim) {
  ActuationSpec s;
  s.type = ActuationSpec::Type::kFirstOrder;
  s.tau = VectorXd::Constant(dim, tau);
  return s;
}

ActuationSpec CrazyflieSpec() {
  ActuationSpec s;
  s.type = ActuationSpec::Type::kLinear;
  safeqp::CrazyflieModel(&s.A, &s.B, &s.C);
  return s;
}

// Time scale s of a built 1-D first_order model with nominal tau, from its
// identified pole: Pzz = exp(-dt / (tau s)).
double MeasuredTimeScale(const ActuationModel& m, double tau) {
  const double dt = 0.1;
  const Identified id = Identify(m, dt);
  return -dt / (tau * std::log(id.Pzz(0, 0)));
}

}  // namespace

TEST_CASE("ActuationSpec::Validate accepts the paper's models", "[sim][actuation]") {
  CHECK(ActuationSpec().Validate(2).empty());
  CHECK(FirstOrderSpec(0.2, 2).Validate(2).empty());
  CHECK(CrazyflieSpec().Validate(2).empty());
  ActuationSpec sl;
  sl.type = ActuationSpec::Type::kSaturatedLag;
  sl.tau = sl.vmax = sl.amax = VectorXd::Ones(2);
  CHECK(sl.Validate(2).empty());
}

TEST_CASE("ActuationSpec::Validate reports DC gain failures with the residual",
          "[sim][actuation]") {
  ActuationSpec s = CrazyflieSpec();
  s.dc_gain_tolerance = 1e-4;
  Problems ps = s.Validate(2);
  INFO(Dump(ps));
  REQUIRE(ps.size() == 1);
  CHECK(ps[0].path == "C");
  CHECK(!ps[0].warning);
  CHECK(ps[0].message.find("0.00106") != std::string::npos);
  s.allow_unverified = true;
  ps = s.Validate(2);
  REQUIRE(ps.size() == 1);
  CHECK(ps[0].warning);
  CHECK(!safeqp::HasErrors(ps));
}

TEST_CASE("ActuationSpec::Validate reports misplaced and negative uncertainty",
          "[sim][actuation]") {
  ActuationSpec ideal;
  ideal.time_scale_sigma = 0.1;
  CHECK(HasProblem(ideal.Validate(2), "uncertainty.time_scale_sigma", "ideal"));
  ideal.time_scale_sigma = 0.0;
  ideal.gain_sigma = 0.1;
  CHECK(HasProblem(ideal.Validate(2), "uncertainty.gain_sigma"));

  ActuationSpec sl;
  sl.type = ActuationSpec::Type::kSaturatedLag;
  sl.tau = sl.vmax = sl.amax = VectorXd::Ones(2);
  sl.time_scale_sigma = 0.1;
  CHECK(sl.Validate(2).empty());
  sl.gain_sigma = 0.1;
  const Problems psl = sl.Validate(2);
  INFO(Dump(psl));
  REQUIRE(psl.size() == 1);
  CHECK(HasProblem(psl, "uncertainty.gain_sigma", "linear and first_order"));

  ActuationSpec fo = FirstOrderSpec(0.2, 2);
  fo.time_scale_sigma = -0.1;
  fo.gain_sigma = -1e-9;
  const Problems pfo = fo.Validate(2);
  CHECK(HasProblem(pfo, "uncertainty.time_scale_sigma", ">= 0"));
  CHECK(HasProblem(pfo, "uncertainty.gain_sigma", ">= 0"));
  fo.time_scale_sigma = std::nan("");
  fo.gain_sigma = std::numeric_limits<double>::infinity();
  CHECK(HasProblem(fo.Validate(2), "uncertainty.time_scale_sigma", "finite"));
  CHECK(HasProblem(fo.Validate(2), "uncertainty.gain_sigma", "finite"));
}

TEST_CASE("ActuationSpec::Validate reports bad lag parameters", "[sim][actuation]") {
  ActuationSpec fo = FirstOrderSpec(0.2, 3);
  CHECK(HasProblem(fo.Validate(2), "tau", "2 entries"));
  fo.tau = (VectorXd(2) << 0.2, 0.0).finished();
  CHECK(HasProblem(fo.Validate(2), "tau", "> 0"));
  ActuationSpec sl;
  sl.type = ActuationSpec::Type::kSaturatedLag;
  sl.tau = VectorXd::Ones(2);
  sl.vmax = (VectorXd(2) << 1.0, -1.0).finished();
  sl.amax = VectorXd::Ones(1);
  const Problems ps = sl.Validate(2);
  CHECK(HasProblem(ps, "vmax", "> 0"));
  CHECK(HasProblem(ps, "amax", "2 entries"));
  ActuationSpec lin = CrazyflieSpec();
  lin.A(0, 0) = lin.A(1, 1) = 0.5;  // first block's poles 0.5 +- 2.92i
  CHECK(HasProblem(lin.Validate(2), "A", "0.5+2.92i"));
}

TEST_CASE("ActuationSpec::Build without uncertainty is the nominal model", "[sim][actuation]") {
  const ActuationSpec s = CrazyflieSpec();
  auto m = s.Build(2, 12345);
  const Identified id = Identify(*m, 0.05);
  MatrixXd A, B, C;
  safeqp::CrazyflieModel(&A, &B, &C);
  const Identified ref = Identify(*safeqp::MakeLinearModel(A, B, C), 0.05);
  CHECK(id.Pzz == ref.Pzz);
  CHECK(id.Pzu == ref.Pzu);
  CHECK(id.Cout == C);
}

TEST_CASE("ActuationSpec::Build draws are reproducible per seed and differ between seeds",
          "[sim][actuation]") {
  ActuationSpec s = CrazyflieSpec();
  s.time_scale_sigma = 0.2;
  s.gain_sigma = 0.05;
  const Identified a1 = Identify(*s.Build(2, safeqp::MixSeed(3)), 0.05);
  const Identified a2 = Identify(*s.Build(2, safeqp::MixSeed(3)), 0.05);
  const Identified b = Identify(*s.Build(2, safeqp::MixSeed(4)), 0.05);
  CHECK(a1.Pzz == a2.Pzz);
  CHECK(a1.Pzu == a2.Pzu);
  CHECK(a1.Ppz == a2.Ppz);
  CHECK((a1.Pzz - b.Pzz).norm() > 1e-6);
  CHECK((IdentifiedDcGain(a1) - IdentifiedDcGain(b)).norm() > 1e-6);
  CHECK(safeqp::MixSeed(3) != safeqp::MixSeed(4));
  CHECK(safeqp::MixSeed(3) == safeqp::MixSeed(3));
}

TEST_CASE("time_scale_sigma scales the poles by 1/s and keeps the DC gain", "[sim][actuation]") {
  const double dt = 0.05;
  SECTION("first_order: exact unit DC gain stays exact") {
    ActuationSpec s = FirstOrderSpec(0.4, 2);
    s.time_scale_sigma = 0.3;
    for (std::uint64_t k = 0; k < 20; ++k) {
      auto m = s.Build(2, safeqp::MixSeed(k));
      const Identified id = Identify(*m, dt);
      const MatrixXd G = IdentifiedDcGain(id);
      CAPTURE(k, G);
      CHECK((G - MatrixXd::Identity(2, 2)).norm() < 1e-12);
      const double sc = MeasuredTimeScale(*m, 0.4);
      CHECK(std::fabs(std::log(sc)) > 1e-6);
      CHECK(std::fabs(std::log(sc)) < 5.0 * 0.3);
      // Both axes slowed by the same s.
      CHECK(id.Pzz(0, 0) == Approx(id.Pzz(1, 1)).epsilon(1e-14));
    }
  }
  SECTION("crazyflie: every pole scaled by the same 1/s, DC gain residual unchanged") {
    ActuationSpec s = CrazyflieSpec();
    s.time_scale_sigma = 0.3;
    MatrixXd A, B, C;
    safeqp::CrazyflieModel(&A, &B, &C);
    const auto nominal = SortedPoles(Poles(A));
    const double r0 = safeqp::DcGainResidual(A, B, C);
    ActuationSpec fo = FirstOrderSpec(0.4, 1);
    fo.time_scale_sigma = 0.3;
    int slowed = 0, sped = 0;
    for (std::uint64_t k = 0; k < 10; ++k) {
      const Identified id = Identify(*s.Build(2, safeqp::MixSeed(k)), dt);
      // The same seed gives the same factor for every model type.
      const double sc = MeasuredTimeScale(*fo.Build(1, safeqp::MixSeed(k)), 0.4);
      CAPTURE(k, sc);
      (sc > 1.0 ? slowed : sped)++;
      const auto got = SortedPoles(IdentifiedPoles(id, dt));
      for (size_t i = 0; i < got.size(); ++i) {
        CHECK(std::abs(got[i] - nominal[i] / sc) < 1e-9);
      }
      const MatrixXd R = MatrixXd::Identity(2, 2) - IdentifiedDcGain(id);  // I + C A^-1 B
      const double r = R.jacobiSvd().singularValues()(0);
      CHECK(r == Approx(r0).epsilon(1e-9));
    }
    CHECK(slowed > 0);
    CHECK(sped > 0);
  }
  SECTION("saturated_lag: the model runs s times slower (tau s, amax / s)") {
    ActuationSpec sl;
    sl.type = ActuationSpec::Type::kSaturatedLag;
    sl.tau = VectorXd::Constant(1, 0.3);
    sl.vmax = VectorXd::Constant(1, 2.0);
    sl.amax = VectorXd::Constant(1, 1.5);
    ActuationSpec fo = FirstOrderSpec(0.4, 1);
    fo.time_scale_sigma = sl.time_scale_sigma = 0.3;
    auto nominal = safeqp::MakeSaturatedLagModel(sl.tau, sl.vmax, sl.amax);
    for (std::uint64_t k = 0; k < 5; ++k) {
      const double sc = MeasuredTimeScale(*fo.Build(1, safeqp::MixSeed(k)), 0.4);
      auto built = sl.Build(1, safeqp::MixSeed(k));
      // v_s(t) = v_n(t / s), p_s(t) = s p_n(t / s): 100 steps of s dt vs 100 of dt.
      auto st_s = built->Discretize(0.01 * sc);
      auto st_n = nominal->Discretize(0.01);
      double ps = 0, zs = 0, pn = 0, zn = 0;
      const double u = 1.8;
      for (int i = 0; i < 100; ++i) {
        st_s->Step(&ps, &zs, &u);
        st_n->Step(&pn, &zn, &u);
      }
      CAPTURE(k, sc);
      CHECK(zs == Approx(zn).epsilon(1e-12));
      CHECK(ps == Approx(sc * pn).epsilon(1e-12));
    }
  }
}

TEST_CASE("gain_sigma moves the DC gain to g I", "[sim][actuation]") {
  ActuationSpec s = FirstOrderSpec(0.4, 2);
  s.gain_sigma = 0.1;
  std::vector<double> g;
  for (std::uint64_t k = 0; k < 2000; ++k) {
    auto m = s.Build(2, safeqp::MixSeed(k));
    const Identified id = Identify(*m, 0.1);
    const MatrixXd G = IdentifiedDcGain(id);
    // Poles untouched by the gain: Pzz = exp(-dt / tau).
    REQUIRE(id.Pzz(0, 0) == Approx(std::exp(-0.1 / 0.4)).epsilon(1e-13));
    REQUIRE(std::fabs(G(0, 1)) < 1e-14);
    REQUIRE(G(0, 0) == Approx(G(1, 1)).epsilon(1e-13));
    g.push_back(G(0, 0));
  }
  // (g - 1) / sigma is standard normal: mean within 4 standard errors
  // (1/sqrt(2000) = 0.022), standard deviation within 4 of its ~0.016.
  double mean = 0.0, var = 0.0;
  for (double x : g) mean += (x - 1.0) / 0.1;
  mean /= g.size();
  for (double x : g) var += ((x - 1.0) / 0.1 - mean) * ((x - 1.0) / 0.1 - mean);
  const double sd = std::sqrt(var / (g.size() - 1));
  CHECK(std::fabs(mean) < 0.09);
  CHECK(std::fabs(sd - 1.0) < 0.065);
  // A moved gain fails Assumption 1 by |g - 1|.
  ActuationSpec lin = CrazyflieSpec();
  lin.gain_sigma = 0.1;
  const Identified id = Identify(*lin.Build(2, safeqp::MixSeed(1)), 0.05);
  const Identified nominal = Identify(*CrazyflieSpec().Build(2, 0), 0.05);
  const MatrixXd G = IdentifiedDcGain(id), G0 = IdentifiedDcGain(nominal);
  const double ratio = G(0, 0) / G0(0, 0);
  CHECK(std::fabs(ratio - 1.0) > 1e-6);
  CHECK((G - ratio * G0).norm() < 1e-12);
}

TEST_CASE("time_scale_sigma draws log(s) / sigma standard normal", "[sim][actuation]") {
  const double sigma = 0.25;
  ActuationSpec s = FirstOrderSpec(0.5, 1);
  s.time_scale_sigma = sigma;
  ActuationSpec both = s;
  both.gain_sigma = 0.3;
  const int kSeeds = 2000;
  std::vector<double> x;
  int within1 = 0;
  for (int k = 0; k < kSeeds; ++k) {
    const double sc = MeasuredTimeScale(*s.Build(1, safeqp::MixSeed(k)), 0.5);
    if (k < 50) {
      // The draw of s does not depend on whether gain_sigma is switched on:
      // with gain_sigma the pole (Pzz) is the same.
      const Identified a = Identify(*s.Build(1, safeqp::MixSeed(k)), 0.1);
      const Identified b = Identify(*both.Build(1, safeqp::MixSeed(k)), 0.1);
      CHECK(b.Pzz(0, 0) == Approx(a.Pzz(0, 0)).epsilon(1e-14));
    }
    x.push_back(std::log(sc) / sigma);
    if (std::fabs(x.back()) <= 1.0) ++within1;
  }
  double mean = 0.0, var = 0.0;
  for (double v : x) mean += v;
  mean /= kSeeds;
  for (double v : x) var += (v - mean) * (v - mean);
  const double sd = std::sqrt(var / (kSeeds - 1));
  // Tolerances: 4 standard errors (mean 1/sqrt(n) = 0.022, sd ~1/sqrt(2n) =
  // 0.016, P(|x| <= 1) = 0.6827 with standard error 0.0104).
  CAPTURE(mean, sd, within1);
  CHECK(std::fabs(mean) < 0.09);
  CHECK(std::fabs(sd - 1.0) < 0.065);
  CHECK(std::fabs(within1 / double(kSeeds) - 0.6827) < 0.042);
}
