// Identification beyond the quadrotor's shape of data: input delay (fitted in
// samples, written as Pade states), against synthetic truths simulated here by
// the matrix exponential (an independent reference, not the fit's modal code).
#include <unistd.h>

#include <Eigen/Dense>
#include <catch2/catch.hpp>
#include <cmath>
#include <complex>
#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <unsupported/Eigen/MatrixFunctions>
#include <vector>

#include "safeqp/ident/delay.h"
#include "safeqp/ident/evaluate.h"
#include "safeqp/ident/identify.h"
#include "safeqp/ident/model_file.h"
#include "safeqp/ident/verify.h"

namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using namespace safeqp::ident;

// Temporary files named after the process id (parallel ctest processes).
std::string TempPath(const std::string& name) {
  return "/tmp/safeqp_test_ident_general_" + std::to_string(::getpid()) + "_" + name;
}

// Exact ZOH simulation of z' = A z + B u(t - delay h), y = C z + D u(t - delay h),
// on a regular grid of step h: the input is piecewise constant on the grid, so
// the delayed input over step k is u_k-delay exactly. `warmup` samples (with
// their true, non-held inputs) are simulated and dropped so the record starts
// in a nonzero state. Returns T rows of [t, u (m), y (p)].
MatrixXd Simulate(const MatrixXd& A, const MatrixXd& B, const MatrixXd& C, const MatrixXd& D,
                  int delay, double h, int T, int warmup, std::mt19937& rng) {
  const int nz = static_cast<int>(A.rows()), m = static_cast<int>(B.cols());
  const int p = static_cast<int>(C.rows()), total = T + warmup;
  // Random piecewise-constant levels held 5-20 samples.
  std::uniform_real_distribution<double> level(-1, 1);
  std::uniform_int_distribution<int> hold(5, 20);
  MatrixXd u(total, m);
  for (int a = 0; a < m; ++a) {
    for (int k = 0; k < total;) {
      const int n = hold(rng);
      const double v = level(rng);
      for (int i = 0; i < n && k < total; ++i, ++k) u(k, a) = v;
    }
  }
  MatrixXd M = MatrixXd::Zero(nz + m, nz + m);
  M.topLeftCorner(nz, nz) = A * h;
  M.topRightCorner(nz, m) = B * h;
  const MatrixXd E = M.exp();
  const MatrixXd Phi = E.topLeftCorner(nz, nz), G = E.topRightCorner(nz, m);
  MatrixXd out(T, 1 + m + p);
  VectorXd z = VectorXd::Zero(nz);
  for (int k = 0; k < total; ++k) {
    const VectorXd ud = u.row(std::max(k - delay, 0)).transpose();
    if (k >= warmup) {
      const int r = k - warmup;
      out(r, 0) = 0.2 + r * h;
      out.block(r, 1, 1, m) = u.row(k);
      out.block(r, 1 + m, 1, p) = (C * z + D * ud).transpose();
    }
    z = Phi * z + G * ud;
  }
  return out;
}

// Writes the table with header `names` and returns the path.
std::string WriteTable(const std::string& name, const std::vector<std::string>& names,
                       const MatrixXd& rows) {
  const std::string path = TempPath(name);
  std::ofstream f(path);
  for (size_t i = 0; i < names.size(); ++i) f << (i ? "," : "") << names[i];
  f << "\n";
  f.precision(17);
  for (int r = 0; r < rows.rows(); ++r) {
    for (int c = 0; c < rows.cols(); ++c) f << (c ? "," : "") << rows(r, c);
    f << "\n";
  }
  return path;
}

IdentifyReport RunYaml(const std::string& name, const std::string& yaml) {
  const std::string path = TempPath(name);
  std::ofstream(path) << yaml;
  IdentConfig c;
  std::vector<safeqp::LoadMessage> errors, warnings;
  const bool ok = ReadIdentConfig(path, &c, &errors, &warnings);
  for (const auto& e : errors) INFO(e.ToString());
  REQUIRE(ok);
  IdentifyReport r;
  const safeqp::ident::IdentifyOutcome rc = Identify(c, &r, &errors);
  for (const auto& e : errors) INFO(e.ToString());
  REQUIRE(rc == safeqp::ident::IdentifyOutcome::kIdentified);
  for (const OrderResult& o : r.orders) {
    INFO("order " << o.order << " delay " << o.delay << ": " << o.fit.termination);
    REQUIRE(o.ok);
    CHECK(o.fit.status == safeqp::ident::FitStatus::kConverged);
  }
  std::remove(path.c_str());
  return r;
}

// A lightly damped pair and a real pole, unit DC gain (v follows v*).
void SisoTruth(MatrixXd* A, MatrixXd* B, MatrixXd* C) {
  A->resize(3, 3);
  *A << -1.5, 3.0, 0.0, -3.0, -1.5, 0.0, 0.0, 0.0, -6.0;
  B->resize(3, 1);
  *B << 1.0, 0.5, 2.0;
  C->resize(1, 3);
  *C << 1.0, 1.0, 1.0;
  *C *= -1.0 / (*C * A->inverse() * *B)(0, 0);  // -C A^-1 B = 1
}

}  // namespace

TEST_CASE("the Pade delay is all-pass with unit DC gain and matches the dead time's phase",
          "[ident]") {
  for (int N = 1; N <= 6; ++N) {
    const double tau = 0.137;
    MatrixXd A, B, C;
    double D;
    PadeDelay(tau, N, &A, &B, &C, &D);
    INFO("order " << N);
    const Eigen::VectorXcd poles = A.eigenvalues();
    for (int i = 0; i < poles.size(); ++i) CHECK(poles[i].real() < 0);
    CHECK((C * A.inverse() * B)(0, 0) == Approx(D - 1.0).margin(1e-12));  // H(0) = 1
    for (double x : {0.1, 0.5, 1.0, 3.0}) {
      const double w = x / tau;
      const Eigen::MatrixXcd R = (std::complex<double>(0, w) * Eigen::MatrixXcd::Identity(N, N) -
                                  A.cast<std::complex<double>>())
                                     .inverse();
      const std::complex<double> H =
          (C.cast<std::complex<double>>() * R * B.cast<std::complex<double>>())(0, 0) + D;
      CHECK(std::abs(H) == Approx(1.0).epsilon(1e-10));
      // The [N/N] Pade phase error: (N!)^2 / ((2N)! (2N + 1)!) x^(2N+1) to leading order.
      double bound = 1.0;
      for (int k = 1; k <= N; ++k) bound *= static_cast<double>(k) * k;
      for (int k = 1; k <= 2 * N + 1; ++k) bound /= k * (k <= 2 * N ? k : 1.0);
      bound *= 2.0 * std::pow(x, 2 * N + 1);
      if (x <= 1.0) {
        CHECK(std::abs(std::arg(H * std::exp(std::complex<double>(0, x)))) <= bound + 1e-13);
      }
    }
  }
}

TEST_CASE("identify recovers a known input delay and writes it as verified Pade states",
          "[ident]") {
  MatrixXd A, B, C;
  SisoTruth(&A, &B, &C);
  std::mt19937 rng(11);
  const int delay = 3;
  const MatrixXd rows = Simulate(A, B, C, MatrixXd::Zero(1, 1), delay, 0.05, 400, 30, rng);
  const std::string log = WriteTable("delay.csv", {"t", "u", "v"}, rows);
  const IdentifyReport r =
      RunYaml("delay.yaml", "data: {file: " + log +
                                ", time: t, inputs: [u], outputs: [v]}\n"
                                "split: {by: time, estimation_fraction: 0.7}\n"
                                "model: {order: 3, delay: [0, 6], starts: 1}\n");
  REQUIRE(r.delay.size() == 1);
  CHECK(std::abs(r.delay[0] - delay) <= 1);
  CHECK(r.delay_seconds[0] == Approx(r.delay[0] * 0.05).epsilon(1e-9));
  CHECK(r.best().eval.set[1].output[0].Fit() > 99.0);
  // Every other delay fits worse than the true one.
  for (const OrderResult& o : r.orders) {
    if (o.delay != r.delay[0]) CHECK(o.fit.final_cost > r.best().fit.final_cost);
  }
  // The written model: order-3 Pade states in front, Hurwitz, the same DC gain.
  const int nz = static_cast<int>(r.best().fit.A.rows());
  CHECK(r.A_out.rows() == nz + 3);
  CHECK(r.verify.hurwitz);
  CHECK(
      r.verify.dc_residual ==
      Approx(safeqp::DcGainResidual(r.best().fit.A, r.best().fit.B, r.best().fit.C)).margin(1e-9));
  const std::string model = TempPath("delay_model.yaml");
  std::string why;
  REQUIRE(WriteIdentifiedModel(model, r, &why));
  LinearModelFile mf;
  std::vector<safeqp::LoadMessage> errors;
  REQUIRE(ReadModelFile(model, &mf, &errors));
  CHECK(mf.A.rows() == nz + 3);
  // On the undelayed data the Pade model stands in for the dead time: its
  // validation fit is close to the exact delay's.
  const Evaluation e = EvaluateModel("pade", mf.A, mf.B, mf.C, r.data);
  CHECK(e.set[1].output[0].Fit() > 97.0);
  std::remove(model.c_str());
  std::remove(log.c_str());
}

namespace {

// Relative distance of every true pole to the nearest identified one.
double PoleError(const MatrixXd& A_true, const MatrixXd& A_id) {
  const Eigen::VectorXcd t = A_true.eigenvalues(), e = A_id.eigenvalues();
  double worst = 0.0;
  for (int i = 0; i < t.size(); ++i) {
    double best = INFINITY;
    for (int j = 0; j < e.size(); ++j)
      best = std::min(best, std::abs(t[i] - e[j]) / std::abs(t[i]));
    worst = std::max(worst, best);
  }
  return worst;
}

// Writes rows without a header, whitespace-separated.
std::string WriteHeaderless(const std::string& name, const MatrixXd& rows) {
  const std::string path = TempPath(name);
  std::ofstream f(path);
  f.precision(17);
  f << "# no header: the names are in data.columns\n";
  for (int r = 0; r < rows.rows(); ++r) {
    for (int c = 0; c < rows.cols(); ++c) f << (c ? " " : "") << rows(r, c);
    f << "\n";
  }
  return path;
}

}  // namespace

TEST_CASE("identify recovers a 3-output, 2-input truth from two headerless files", "[ident]") {
  MatrixXd A(3, 3), B(3, 2), C(3, 3);
  A << -1.0, 2.5, 0.0, -2.5, -1.0, 0.0, 0.0, 0.0, -4.0;
  B << 1.0, 0.0, 0.5, 1.0, -1.0, 2.0;
  C << 1.0, 0.0, 0.5, 0.0, 1.0, -1.0, 0.7, 0.3, 1.0;
  std::mt19937 rng(5);
  const MatrixXd one = Simulate(A, B, C, MatrixXd::Zero(3, 2), 0, 0.05, 300, 20, rng);
  const MatrixXd two = Simulate(A, B, C, MatrixXd::Zero(3, 2), 0, 0.05, 200, 20, rng);
  const std::string f1 = WriteHeaderless("mimo1.txt", one), f2 = WriteHeaderless("mimo2.txt", two);
  const IdentifyReport r =
      RunYaml("mimo.yaml", "data:\n  file: [" + f1 + ", " + f2 +
                               "]\n  columns: [t, a, b, y1, y2, y3]\n  time: t\n  inputs: [a, b]\n"
                               "  outputs: [y1, y2, y3]\n  units: {inputs: V, outputs: rad/s}\n"
                               "split: {by: time, estimation_fraction: 0.6}\n"
                               "model: {order: 3, starts: 1}\n");
  REQUIRE(r.data.m == 2);
  REQUIRE(r.data.p == 3);
  REQUIRE(r.data.record_keys.size() == 2);  // each file its own record
  CHECK(r.data.RecordName(1).find("mimo2.txt") != std::string::npos);
  CHECK(r.data.Samples(false) + r.data.Samples(true) == 500);
  CHECK(PoleError(A, r.best().fit.A) < 1e-6);
  for (int a = 0; a < 3; ++a) CHECK(r.best().eval.set[1].output[a].Fit() > 99.99);
  CHECK_FALSE(r.verified);  // not an actuation model: v and v* differ in dimension
  const std::string text = IdentifyText(r);
  CHECK(text.find("RMSE rad/s") != std::string::npos);
  CHECK(text.find("not applicable") != std::string::npos);
  std::remove(f1.c_str());
  std::remove(f2.c_str());
}

TEST_CASE("identify recovers a direct feedthrough D", "[ident]") {
  MatrixXd A, B, C;
  SisoTruth(&A, &B, &C);
  MatrixXd D(1, 1);
  D << 0.4;
  std::mt19937 rng(7);
  const MatrixXd rows = Simulate(A, B, C, D, 0, 0.05, 400, 20, rng);
  const std::string log = WriteTable("feedthrough.csv", {"t", "u", "y"}, rows);
  const IdentifyReport r =
      RunYaml("feedthrough.yaml", "data: {file: " + log +
                                      ", time: t, inputs: [u], outputs: [y]}\n"
                                      "split: {by: time, estimation_fraction: 0.7}\n"
                                      "model: {order: 3, feedthrough: true, starts: 1}\n");
  REQUIRE(r.D_out.rows() == 1);
  CHECK(r.D_out(0, 0) == Approx(0.4).margin(1e-6));
  CHECK(PoleError(A, r.best().fit.A) < 1e-6);
  CHECK(r.best().eval.set[1].output[0].Fit() > 99.99);
  std::remove(log.c_str());
}

TEST_CASE("detrend removes each segment's mean or least-squares line", "[ident]") {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> U(-1, 1);
  MatrixXd rows(60, 3);
  for (int k = 0; k < 60; ++k) {
    const double t = 0.1 * k;
    rows.row(k) << t, 2.0 + 0.5 * t + U(rng), -1.0 + 3.0 * t + U(rng);
  }
  const std::string log = WriteTable("detrend.csv", {"t", "u", "y"}, rows);
  for (const char* kind : {"none", "mean", "linear"}) {
    const std::string path = TempPath("detrend.yaml");
    std::ofstream(path) << "data: {file: " << log
                        << ", time: t, inputs: [u], outputs: [y], detrend: " << kind
                        << "}\nmodel: {order: 2}\n";
    IdentConfig c;
    std::vector<safeqp::LoadMessage> errors, warnings;
    REQUIRE(ReadIdentConfig(path, &c, &errors, &warnings));
    Dataset d;
    REQUIRE(LoadDataset(c, &d, &errors, &warnings));
    REQUIRE(d.segments.size() == 1);
    const Segment& s = d.segments[0];
    // The reference: the raw columns minus their mean / least-squares line, by the normal
    // equations.
    const VectorXd t = rows.col(0);
    for (int col = 1; col <= 2; ++col) {
      const VectorXd raw = rows.col(col);
      const VectorXd got = col == 1 ? VectorXd(s.u.col(0)) : VectorXd(s.y.col(0));
      VectorXd want = raw;
      if (std::string(kind) == "mean") want.array() -= raw.mean();
      if (std::string(kind) == "linear") {
        const double tm = t.mean(), ym = raw.mean();
        const double slope =
            ((t.array() - tm) * (raw.array() - ym)).sum() / (t.array() - tm).square().sum();
        want = raw.array() - ym - slope * (t.array() - tm);
      }
      INFO(kind << " column " << col);
      CHECK((got - want).cwiseAbs().maxCoeff() < 1e-12);
    }
    std::remove(path.c_str());
  }
  std::remove(log.c_str());
}
