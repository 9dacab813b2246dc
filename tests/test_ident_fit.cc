// Identification (identification/safeqp/ident): the model family and its exact
// discretisation against the core's matrix-exponential ZOH (an independent
// reference), recovery of the SPEC section 4 model from synthetic logs
// (identification/data, made by tools/make_synthetic_log.py with an exact
// simulation), the noise floor, and the real flight log of the paper against
// the paper's own model.
#include <unistd.h>

#include <Eigen/Dense>
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <complex>
#include <cstdio>
#include <random>
#include <string>
#include <tuple>
#include <unsupported/Eigen/MatrixFunctions>
#include <vector>

#include "safeqp/core/actuation.h"
#include "safeqp/ident/evaluate.h"
#include "safeqp/ident/identify.h"
#include "safeqp/ident/modal_model.h"
#include "safeqp/ident/model_file.h"
#include "safeqp/io/scenario_loader.h"

namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using namespace safeqp::ident;

std::string DataPath(const std::string& name) {
  return std::string(SAFEQP_SOURCE_DIR) + "/identification/data/" + name;
}

IdentConfig LoadConfig(const std::string& name) {
  IdentConfig c;
  std::vector<safeqp::LoadMessage> errors, warnings;
  const bool ok = ReadIdentConfig(DataPath(name), &c, &errors, &warnings);
  for (const auto& e : errors) INFO(e.ToString());
  REQUIRE(ok);
  return c;
}

// Runs the pipeline (a model must be identified); unless `allow_unconverged`,
// every order fitted must report "converged".
IdentifyReport Run(const IdentConfig& c, bool allow_unconverged = false) {
  IdentifyReport r;
  std::vector<safeqp::LoadMessage> errors;
  const safeqp::ident::IdentifyOutcome rc = Identify(c, &r, &errors);
  for (const auto& e : errors) INFO(e.ToString());
  REQUIRE(rc == safeqp::ident::IdentifyOutcome::kIdentified);
  for (const OrderResult& o : r.orders) {
    INFO("order " << o.order << " axis " << o.axis << ": " << ToString(o.fit.status) << ", "
                  << o.fit.termination);
    REQUIRE(o.ok);
    if (!allow_unconverged) CHECK(o.fit.status == safeqp::ident::FitStatus::kConverged);
  }
  return r;
}

// Relative distance of every true pole to the nearest identified one.
double WorstPoleError(const MatrixXd& A_true, const MatrixXd& A_id) {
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

Segment RandomSegment(int T, int m, int p, std::mt19937& rng) {
  std::uniform_real_distribution<double> U(-1, 1);
  Segment s;
  s.t.resize(T);
  s.u.resize(T, m);
  s.y = MatrixXd::Zero(T, p);
  double t = 0.3;
  for (int k = 0; k < T; ++k) {
    s.t[k] = t;
    t += 0.05 * (1.0 + 0.3 * U(rng)) * (k % 17 == 0 ? 2.0 : 1.0);  // uneven, with gaps
    for (int a = 0; a < m; ++a) s.u(k, a) = U(rng);
  }
  return s;
}

}  // namespace

// Reference discretisation of one block by the general matrix exponential, in long
// double: Van Loan's exp([A I 0; 0 0 I; 0 0 0] h) = [Phi G1 G2; ...], after the
// similarity diag(1, c) that balances [-s 1; -q -s] (c = sqrt(max(|q|, 1))), which
// keeps the exponential of the scaled matrix well conditioned.
using MatL = Eigen::Matrix<long double, Eigen::Dynamic, Eigen::Dynamic>;
void ReferenceBlockStep(int n, long double s, long double q, long double h, MatL X[3]) {
  const long double c = std::sqrt(std::max(std::fabs(q), 1.0L));
  MatL M = MatL::Zero(3 * n, 3 * n);
  M(0, 0) = -s;
  if (n == 2) M(0, 1) = c, M(1, 0) = -q / c, M(1, 1) = -s;
  M.block(0, n, n, n).setIdentity();
  M.block(n, 2 * n, n, n).setIdentity();
  const MatL E = (M * h).exp();
  MatL D = MatL::Identity(n, n), Di = MatL::Identity(n, n);
  if (n == 2) D(1, 1) = c, Di(1, 1) = 1 / c;
  for (int k = 0; k < 3; ++k) X[k] = D * E.block(0, k * n, n, n) * Di;
}

double RelErr(int n, const double* x, const MatL& ref) {
  long double e = 0, r = 0;
  for (int i = 0; i < n * n; ++i) {
    const long double v = ref(i / n, i % n);
    e += (x[i] - v) * (x[i] - v);
    r += v * v;
  }
  return static_cast<double>(std::sqrt(e / std::max(r, 1e-300L)));
}

TEST_CASE("closed-form block discretisation equals the matrix exponential for any step",
          "[ident]") {
  // Random blocks of the parameterisation (s = sigma + e^a, q = e^b - e^{2a}:
  // complex pairs, real pairs far apart, near-coincident poles) and steps over
  // eight decades, |lambda| h up to 20.
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> U(0, 1);
  double worst[3] = {0, 0, 0}, worst_ds = 0, worst_dq = 0;
  int regimes[4] = {0, 0, 0, 0};  // real mode, near-coincident, real pair, complex pair
  for (int it = 0; it < 4000; ++it) {
    const int n = it % 5 == 0 ? 1 : 2;
    const double a = std::log(1e-3) + U(rng) * std::log(1e6);
    const double spread = U(rng) < 0.3 ? 1e-7 : 1.0;  // q close to 0 (coincident poles)
    const double b = 2 * a + (2 * U(rng) - 1) * std::log(1e4) * spread;
    const double ea = std::exp(a), s = 1e-3 + ea, q = n == 2 ? std::exp(b) - ea * ea : 0.0;
    double h = std::exp(std::log(1e-4) + U(rng) * std::log(1e4));
    const double lam = std::max(s, std::sqrt(std::fabs(q)));
    if (lam * h > 20) h = 20 / lam * (0.05 + 0.95 * U(rng));
    const double delta = -q * h * h;
    ++regimes[n == 1 ? 0 : std::fabs(delta) <= 0.25 ? 1 : delta > 0 ? 2 : 3];
    BlockStep bs;
    BlockStepExact(n, s, q, h, &bs);
    MatL X[3];
    ReferenceBlockStep(n, s, q, h, X);
    for (int k = 0; k < 3; ++k) {
      const double e = RelErr(n, bs.X[k], X[k]);
      INFO("n " << n << " s " << s << " q " << q << " h " << h << " matrix " << k);
      CHECK(e < 1e-12);
      worst[k] = std::max(worst[k], e);
    }
    // Derivatives against central differences of the reference (long double; steps
    // at the natural scales 1/h of s and 1/h^2 of q).
    for (int par = 0; par < n; ++par) {
      const long double step = par == 0 ? 1e-6L * std::max(s, 1.0 / h)
                                        : 1e-6L * std::max({std::fabs(q), s * s, 1.0 / (h * h)});
      MatL P[3], Mn[3];
      ReferenceBlockStep(n, s + (par == 0 ? step : 0), q + (par == 1 ? step : 0), h, P);
      ReferenceBlockStep(n, s - (par == 0 ? step : 0), q - (par == 1 ? step : 0), h, Mn);
      for (int k = 0; k < 3; ++k) {
        const MatL fd = (P[k] - Mn[k]) / (2 * step);
        const double e = RelErr(n, par == 0 ? bs.ds[k] : bs.dq[k], fd);
        INFO("n " << n << " s " << s << " q " << q << " h " << h << " d/d" << (par ? "q" : "s")
                  << " of " << k);
        CHECK(e < 1e-7);
        (par == 0 ? worst_ds : worst_dq) = std::max(par == 0 ? worst_ds : worst_dq, e);
      }
    }
  }
  for (int r : regimes) CHECK(r > 100);  // every branch of the closed form was exercised
  WARN("worst relative errors: Phi " << worst[0] << ", G1 " << worst[1] << ", G2 " << worst[2]
                                     << "; d/ds " << worst_ds << ", d/dq " << worst_dq);
}

TEST_CASE("modal simulation equals the core's matrix-exponential ZOH on uneven steps", "[ident]") {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(-1, 1);
  for (const bool position : {false, true}) {
    for (const bool offset : {false, true}) {
      ModalStructure s;
      s.m = 2;
      s.p = 2;
      s.position = position;
      s.offset = offset;
      s.sigma_min = 0.01;
      s.blocks =
          std::vector<int>{2, 2, 1, 2};  // a complex pair, a real pair, a real mode, a fast pair
      std::vector<double> theta(s.num_params());
      for (double& v : theta) v = U(rng);
      theta[0] = std::log(1.5), theta[1] = std::log(40.0);    // -1.51 +/- 6.2i
      theta[2] = std::log(3.0), theta[3] = std::log(4.0);     // q = 4 - 9 < 0: real poles
      theta[4] = std::log(0.7);                               // real -0.71
      theta[5] = std::log(20.0), theta[6] = std::log(800.0);  // |lambda| h > 1/2: doublings
      MatrixXd A, B, C;
      ModalToMatrices(s, theta.data(), &A, &B, &C);
      REQUIRE(A.eigenvalues().real().maxCoeff() < -s.sigma_min);
      const Segment seg = RandomSegment(80, 2, 2, rng);
      VectorXd x0(s.x0_size());
      for (int i = 0; i < x0.size(); ++i) x0[i] = U(rng);
      const StepPlan plan = MakeStepPlan(seg.t);
      std::vector<double> u(80 * 2), y(80 * 2);
      for (int k = 0; k < 80; ++k) u[2 * k] = seg.u(k, 0), u[2 * k + 1] = seg.u(k, 1);
      SimulateModal(s, theta.data(), x0.data(), plan, u.data(), 80, y.data());
      LinearSimulator ref(A, B, C, position, offset);
      const MatrixXd yr = ref.Simulate(seg, x0);
      double err = 0.0, scale = 0.0;
      for (int k = 0; k < 80; ++k) {
        for (int a = 0; a < 2; ++a) {
          err = std::max(err, std::fabs(y[2 * k + a] - yr(k, a)));
          scale = std::max(scale, std::fabs(yr(k, a)));
        }
      }
      INFO("position " << position << " offset " << offset);
      CHECK(err < 1e-11 * std::max(1.0, scale));
    }
  }
}

TEST_CASE("the unit-DC-gain projection makes C A^-1 B = -I exactly", "[ident]") {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> U(-1, 1);
  ModalStructure s;
  s.m = 2;
  s.p = 2;
  s.unit_dc = true;
  s.blocks = std::vector<int>{2, 2, 1};
  std::vector<double> theta(s.num_params());
  for (double& v : theta) v = U(rng);
  MatrixXd A, B, C;
  ModalToMatrices(s, theta.data(), &A, &B, &C);
  CHECK(safeqp::DcGainResidual(A, B, C) < 1e-12);
}

TEST_CASE("a pair block represents complex and real poles, always Hurwitz", "[ident]") {
  for (const auto& [re1, re2, im] : {std::tuple<double, double, double>{-2.0, -2.0, 5.0},
                                     {-0.5, -7.0, 0.0},
                                     {-3.0, -3.0000001, 0.0}}) {
    ModalStructure s;
    s.blocks = std::vector<int>{2};
    s.sigma_min = 0.1;
    std::vector<double> theta(s.num_params(), 0.0);
    PairParameters(re1, re2, im, s.sigma_min, &theta[0], &theta[1]);
    MatrixXd A, B, C;
    ModalToMatrices(s, theta.data(), &A, &B, &C);
    const Eigen::VectorXcd ev = A.eigenvalues();
    const std::complex<double> a = ev[0], b = ev[1];
    if (im > 0) {
      CHECK(std::max(a.imag(), b.imag()) == Approx(im));
      CHECK(a.real() == Approx(re1));
    } else {
      CHECK(std::max(a.real(), b.real()) == Approx(re1).epsilon(1e-5));
      CHECK(std::min(a.real(), b.real()) == Approx(re2).epsilon(1e-5));
    }
  }
  // Any parameters: Hurwitz with margin sigma_min.
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> U(-6, 6);
  for (int trial = 0; trial < 200; ++trial) {
    ModalStructure s;
    s.blocks = std::vector<int>{2};
    s.sigma_min = 0.05;
    std::vector<double> theta(s.num_params(), 0.0);  // B and C entries stay zero
    theta[0] = U(rng), theta[1] = U(rng);
    MatrixXd A, B, C;
    ModalToMatrices(s, theta.data(), &A, &B, &C);
    CHECK(A.eigenvalues().real().maxCoeff() < -s.sigma_min * (1 - 1e-9));
  }
}

TEST_CASE("identify recovers the SPEC model from noiseless synthetic positions", "[ident]") {
  const IdentifyReport r = Run(LoadConfig("synthetic_clean.yaml"));
  MatrixXd A, B, C;
  safeqp::CrazyflieModel(&A, &B, &C);
  const OrderResult& m = r.best();
  CHECK(m.fit.converged);
  CHECK(WorstPoleError(A, m.fit.A) < 1e-3);
  for (int set = 0; set < 2; ++set) {
    for (int a = 0; a < 2; ++a) {
      CHECK(m.eval.set[set].velocity[a].Fit() >= 99.9);
      CHECK(m.eval.set[set].output[a].Fit() >= 99.9);
    }
  }
  // The DC residual is the true model's (the rounded coefficients give 1.06e-3).
  CHECK(r.verify.dc_residual == Approx(safeqp::DcGainResidual(A, B, C)).epsilon(1e-3));
  CHECK(r.verify.hurwitz);
}

TEST_CASE("identify recovers the SPEC model from irregularly sampled positions", "[ident]") {
  // Lognormal steps of 16-600 ms, timestamps to 1e-7 s: nearly every step distinct.
  const IdentConfig c = LoadConfig("synthetic_irregular.yaml");
  Dataset d;
  std::vector<safeqp::LoadMessage> errors, warnings;
  REQUIRE(LoadDataset(c, &d, &errors, &warnings));
  int distinct = 0, steps = 0;
  double hmin = INFINITY, hmax = 0.0;
  for (const Segment& s : d.segments) {
    const StepPlan plan = MakeStepPlan(s.t);
    distinct += static_cast<int>(plan.steps.size());
    steps += s.samples() - 1;
    for (double h : plan.steps) hmin = std::min(hmin, h), hmax = std::max(hmax, h);
  }
  CHECK(distinct > 0.9 * steps);
  CHECK(hmax > 10 * hmin);
  const IdentifyReport r = Run(c);
  MatrixXd A, B, C;
  safeqp::CrazyflieModel(&A, &B, &C);
  const OrderResult& m = r.best();
  CHECK(m.fit.converged);
  CHECK(WorstPoleError(A, m.fit.A) < 1e-2);
  for (int a = 0; a < 2; ++a) CHECK(m.eval.set[1].velocity[a].Fit() >= 99.0);
}

TEST_CASE("identify recovers the SPEC model from noiseless synthetic velocities", "[ident]") {
  const IdentifyReport r = Run(LoadConfig("synthetic_clean_velocity.yaml"));
  MatrixXd A, B, C;
  safeqp::CrazyflieModel(&A, &B, &C);
  CHECK(WorstPoleError(A, r.best().fit.A) < 1e-3);
  for (int a = 0; a < 2; ++a) CHECK(r.best().eval.set[1].velocity[a].Fit() >= 99.9);
}

TEST_CASE("identify gives the same numbers whatever the thread count", "[ident]") {
  // The real log, one SISO fit per axis (run in parallel): with Ceres' own
  // threads, a thread-dependent summation order changed these numbers.
  IdentConfig c = LoadConfig("crazyflie_real_diagonal.yaml");
  c.model.order_min = 2;
  c.model.order_max = 3;
  c.model.threads = 1;
  const IdentifyReport one = Run(c);
  c.model.threads = 3;
  const IdentifyReport three = Run(c);
  REQUIRE(one.orders.size() == three.orders.size());
  for (std::size_t k = 0; k < one.orders.size(); ++k) {
    INFO("order " << one.orders[k].order);
    CHECK(one.orders[k].order == three.orders[k].order);
    CHECK(one.orders[k].fit.final_cost == three.orders[k].fit.final_cost);  // Bitwise.
  }
  CHECK(one.chosen == three.chosen);
  CHECK(one.best().fit.A == three.best().fit.A);
  CHECK(one.best().fit.B == three.best().fit.B);
  CHECK(one.best().fit.C == three.best().fit.C);
}

TEST_CASE("with measurement noise the fit reaches the noise floor", "[ident]") {
  // The log's generator is the compared model: its fit is the noise floor.
  const IdentifyReport r = Run(LoadConfig("synthetic_noisy.yaml"));
  REQUIRE(r.compared.size() == 1);
  const Evaluation& truth = r.compared[0].eval;
  const Evaluation& id = r.best().eval;
  for (int a = 0; a < 2; ++a) {
    const double floor_est = truth.set[0].velocity[a].Fit(),
                 floor_val = truth.set[1].velocity[a].Fit();
    INFO("output " << a << ": floor " << floor_est << " / " << floor_val);
    CHECK(floor_est > 85.0);
    CHECK(floor_est < 99.0);
    // On estimation data the least-squares fit cannot be worse than the truth.
    CHECK(id.set[0].velocity[a].Fit() >= floor_est - 0.01);
    CHECK(id.set[1].velocity[a].Fit() >= floor_val - 0.5);
  }
  MatrixXd A, B, C;
  safeqp::CrazyflieModel(&A, &B, &C);
  CHECK(WorstPoleError(A, r.best().fit.A) < 0.03);
}

TEST_CASE("the identified model file loads into a scenario", "[ident]") {
  const IdentifyReport r = Run(LoadConfig("synthetic_clean.yaml"));
  const std::string path = "/tmp/safeqp_test_ident_model_" + std::to_string(::getpid()) + ".yaml";
  std::string why;
  REQUIRE(WriteIdentifiedModel(path, r, &why));
  LinearModelFile m;
  std::vector<safeqp::LoadMessage> errors;
  REQUIRE(ReadModelFile(path, &m, &errors));
  CHECK((m.A - r.best().fit.A).cwiseAbs().maxCoeff() == 0.0);  // 17 digits: exact round trip
  const std::string scenario =
      "name: identified_model\nsafety: {D: 0.6, D_s: 0.65}\nagents:\n  - position: [-2, 2]\n"
      "    command: {type: constant, velocity: [1, -1]}\n"
      "    actuation: {type: linear, model: " +
      path + "}\nfilters:\n  - type: rprf\n";
  const safeqp::LoadResult lr = safeqp::LoadScenarioString(scenario);
  for (const auto& e : lr.errors) INFO(e.ToString());
  CHECK(lr.ok());
  std::remove(path.c_str());
}

TEST_CASE("real log: the identified model beats the paper's model on validation", "[ident]") {
  // One fixed order keeps this fast; the full order range is the [slow] case below.
  // Order 5: its fit converges (orders 4, 6, 8-10 of this log stop at the iteration
  // limit, identification/README.md "Iteration limits on real data").
  IdentConfig c = LoadConfig("crazyflie_real.yaml");
  c.model.order_min = c.model.order_max = 5;
  const IdentifyReport r = Run(c);
  REQUIRE(r.compared.size() == 1);
  const Evaluation& paper = r.compared[0].eval;
  const Evaluation& id = r.best().eval;
  CHECK(r.data.Segments(true) == 3);  // one RPRF segment per agent
  for (int a = 0; a < 2; ++a) {
    INFO("output " << a << ": identified " << id.set[1].velocity[a].Fit() << ", paper "
                   << paper.set[1].velocity[a].Fit());
    CHECK(id.set[1].velocity[a].Fit() > paper.set[1].velocity[a].Fit());
  }
  for (const auto& [rec, g] : id.record[1]) {
    INFO("agent " << r.data.record_keys[rec]);
    CHECK(g.MeanFit(true) > paper.record[1].at(rec).MeanFit(true));
  }
  CHECK(r.verify.passes());  // the config constrains the DC gain: Assumption 1 holds
}

// How long this takes is measured in bench/ (CPU time), never asserted here: the suite
// runs on busy machines.
TEST_CASE("real log: full identification (three agents, both phases) beats the paper's model",
          "[ident][slow]") {
  const IdentConfig c = LoadConfig("crazyflie_real.yaml");
  IdentifyReport r;
  std::vector<safeqp::LoadMessage> errors;
  const safeqp::ident::IdentifyOutcome rc = Identify(c, &r, &errors);
  REQUIRE(rc == safeqp::ident::IdentifyOutcome::kIdentified);
  for (int a = 0; a < 2; ++a) {
    CHECK(r.best().eval.set[1].velocity[a].Fit() > r.compared[0].eval.set[1].velocity[a].Fit());
  }
}

TEST_CASE("split by record and by time select the documented segments", "[ident]") {
  IdentConfig c = LoadConfig("synthetic_clean.yaml");
  std::vector<safeqp::LoadMessage> errors, warnings;
  c.split.by = SplitConfig::By::kRecord;
  c.split.validation_records = {1.0};
  Dataset d;
  REQUIRE(LoadDataset(c, &d, &errors, &warnings));
  REQUIRE(d.record_keys.size() == 2);
  for (const Segment& s : d.segments) CHECK(s.validation == (d.record_keys[s.record] == 1.0));
  CHECK(d.Samples(true) == 600);  // agent 1: both phases
  c.split.by = SplitConfig::By::kTime;
  c.split.estimation_fraction = 0.75;
  REQUIRE(LoadDataset(c, &d, &errors, &warnings));
  CHECK(d.Segments(false) == 2);
  CHECK(d.Segments(true) == 2);
  for (const Segment& s : d.segments) {
    // Each record spans about 30 s from its first sample: the cut is at 75 % of it.
    if (s.validation) CHECK(s.t[0] > 20.0);
    if (!s.validation) CHECK(s.t[s.samples() - 1] < 25.0);
  }
  CHECK(d.Samples(false) + d.Samples(true) == 1200);
}
