// The barrier families of core/barrier.h against their closed forms (SPEC
// section 2), each family on its own:
//   inverse      mu(s) = 1/(s + D_s)        mu'(s) = -1/(s + D_s)^2
//   exponential  mu(s) = exp(-k s)/D_s      mu'(s) = -k exp(-k s)/D_s
//   linear       alpha(r) = c r             alpha'(r) = c
//   cubic        alpha(r) = c r + c3 r^3    alpha'(r) = c + 3 c3 r^2
// Values are compared with numbers worked out by hand (and with the closed
// forms written here), derivatives with central differences of Mu and Alpha,
// and the class properties (M^-C: decreasing, convex, vanishing; K^e:
// increasing through 0) are checked on a grid.
#include <catch2/catch.hpp>
#include <cmath>
#include <string>

#include "safeqp/core/barrier.h"

namespace {

using safeqp::AlphaFamily;
using safeqp::BarrierParams;
using safeqp::MuFamily;

BarrierParams Make(MuFamily mu, double k, AlphaFamily alpha, double c, double c3) {
  BarrierParams b;
  b.D = 0.4;
  b.D_s = 0.5;
  b.mu = mu;
  b.mu_k = k;
  b.alpha = alpha;
  b.alpha_c = c;
  b.alpha_c3 = c3;
  return b;
}

double RefMu(const BarrierParams& b, double s) {
  return b.mu == MuFamily::kInverse ? 1.0 / (s + b.D_s) : std::exp(-b.mu_k * s) / b.D_s;
}
double RefMuPrime(const BarrierParams& b, double s) {
  return b.mu == MuFamily::kInverse ? -1.0 / ((s + b.D_s) * (s + b.D_s))
                                    : -b.mu_k * std::exp(-b.mu_k * s) / b.D_s;
}
double RefAlpha(const BarrierParams& b, double r) {
  return b.alpha == AlphaFamily::kLinear ? b.alpha_c * r : b.alpha_c * r + b.alpha_c3 * r * r * r;
}
double RefAlphaPrime(const BarrierParams& b, double r) {
  return b.alpha == AlphaFamily::kLinear ? b.alpha_c : b.alpha_c + 3.0 * b.alpha_c3 * r * r;
}

// Central difference of f at x with step h (error O(h^2 f''')).
template <typename F>
double Diff(F f, double x, double h) {
  return (f(x + h) - f(x - h)) / (2.0 * h);
}

const double kS[] = {-0.3, -0.1, 0.0, 0.05, 0.2, 0.5, 1.0, 2.5};
const double kR[] = {-2.0, -0.7, -0.1, 0.0, 0.3, 1.0, 4.0};

}  // namespace

TEST_CASE("Inverse mu is 1/(s + D_s) with derivative -1/(s + D_s)^2", "[barrier]") {
  const BarrierParams b = Make(MuFamily::kInverse, 7.0, AlphaFamily::kLinear, 1.0, 0.0);
  // By hand: D_s = 0.5.
  CHECK(b.Mu(0.0) == Approx(2.0).epsilon(1e-15));
  CHECK(b.Mu(0.5) == Approx(1.0).epsilon(1e-15));
  CHECK(b.Mu(-0.25) == Approx(4.0).epsilon(1e-15));
  CHECK(b.Mu(1.5) == Approx(0.5).epsilon(1e-15));
  for (double s : kS) {
    CAPTURE(s);
    CHECK(b.Mu(s) == Approx(RefMu(b, s)).epsilon(1e-14));
    const double dmu = Diff([&](double x) { return b.Mu(x); }, s, 1e-5);
    CHECK(dmu == Approx(RefMuPrime(b, s)).epsilon(1e-7));
  }
  // mu_k belongs to the exponential family only.
  BarrierParams other = b;
  other.mu_k = 0.1;
  CHECK(other.Mu(0.3) == b.Mu(0.3));
}

TEST_CASE("Exponential mu is exp(-k s)/D_s with derivative -k exp(-k s)/D_s", "[barrier]") {
  const BarrierParams b = Make(MuFamily::kExponential, 2.0, AlphaFamily::kLinear, 1.0, 0.0);
  // By hand: D_s = 0.5, k = 2: mu(s) = 2 exp(-2 s).
  CHECK(b.Mu(0.0) == Approx(2.0).epsilon(1e-15));
  CHECK(b.Mu(0.5) == Approx(0.73575888234288467).epsilon(1e-14));   // 2 e^-1
  CHECK(b.Mu(-0.25) == Approx(3.2974425414002564).epsilon(1e-14));  // 2 e^0.5
  CHECK(b.Mu(1.5) == Approx(0.099574136735727889).epsilon(1e-14));  // 2 e^-3
  for (double k : {0.5, 2.0, 9.0}) {
    BarrierParams bk = b;
    bk.mu_k = k;
    for (double s : kS) {
      CAPTURE(k, s);
      CHECK(bk.Mu(s) == Approx(RefMu(bk, s)).epsilon(1e-14));
      const double dmu = Diff([&](double x) { return bk.Mu(x); }, s, 1e-6);
      CHECK(dmu == Approx(RefMuPrime(bk, s)).epsilon(1e-6));
    }
  }
}

TEST_CASE("Both mu families are in class M^-C and share mu(0) = 1/D_s", "[barrier]") {
  for (MuFamily fam : {MuFamily::kInverse, MuFamily::kExponential}) {
    for (double k : {0.5, 3.0}) {
      BarrierParams b = Make(fam, k, AlphaFamily::kLinear, 1.0, 0.0);
      CAPTURE(safeqp::ToString(fam), k);
      CHECK(b.Mu(0.0) == Approx(1.0 / b.D_s).epsilon(1e-15));
      const double h = 0.01;
      for (double s = -0.45; s < 5.0; s += 0.05) {
        CAPTURE(s);
        CHECK(b.Mu(s + h) < b.Mu(s));                            // strictly decreasing
        CHECK(b.Mu(s + h) + b.Mu(s - h) - 2.0 * b.Mu(s) > 0.0);  // strictly convex
        CHECK(b.Mu(s) > 0.0);
      }
      CHECK(b.Mu(1e4) < 1e-3);                                                     // mu -> 0
      CHECK(std::fabs(Diff([&](double x) { return b.Mu(x); }, 1e4, 1.0)) < 1e-6);  // mu' -> 0
    }
  }
}

TEST_CASE("Linear alpha_V is c r with derivative c", "[barrier]") {
  const BarrierParams b = Make(MuFamily::kInverse, 1.0, AlphaFamily::kLinear, 0.75, 9.0);
  CHECK(b.Alpha(0.0) == 0.0);
  CHECK(b.Alpha(2.0) == Approx(1.5).epsilon(1e-15));
  CHECK(b.Alpha(-4.0) == Approx(-3.0).epsilon(1e-15));
  for (double r : kR) {
    CAPTURE(r);
    CHECK(b.Alpha(r) == Approx(RefAlpha(b, r)).epsilon(1e-15));
    CHECK(Diff([&](double x) { return b.Alpha(x); }, r, 1e-4) ==
          Approx(RefAlphaPrime(b, r)).epsilon(1e-9));
  }
}

TEST_CASE("Cubic alpha_V is c r + c3 r^3 with derivative c + 3 c3 r^2", "[barrier]") {
  const BarrierParams b = Make(MuFamily::kInverse, 1.0, AlphaFamily::kCubic, 0.75, 0.5);
  // By hand: 0.75 r + 0.5 r^3.
  CHECK(b.Alpha(0.0) == 0.0);
  CHECK(b.Alpha(2.0) == Approx(5.5).epsilon(1e-15));
  CHECK(b.Alpha(-2.0) == Approx(-5.5).epsilon(1e-15));
  CHECK(b.Alpha(0.1) == Approx(0.0755).epsilon(1e-14));
  for (double c3 : {0.0, 0.5, 3.0}) {
    BarrierParams bc = b;
    bc.alpha_c3 = c3;
    for (double r : kR) {
      CAPTURE(c3, r);
      CHECK(bc.Alpha(r) == Approx(RefAlpha(bc, r)).epsilon(1e-14));
      const double da = Diff([&](double x) { return bc.Alpha(x); }, r, 1e-5);
      CHECK(da == Approx(RefAlphaPrime(bc, r)).epsilon(1e-7));
      CHECK(da > 0.0);  // class K^e: strictly increasing
    }
  }
}

TEST_CASE("Offset is alpha_V(V - mu(0)) for every pair of families", "[barrier]") {
  for (MuFamily mu : {MuFamily::kInverse, MuFamily::kExponential}) {
    for (AlphaFamily al : {AlphaFamily::kLinear, AlphaFamily::kCubic}) {
      const BarrierParams b = Make(mu, 3.0, al, 0.75, 0.5);
      CAPTURE(safeqp::ToString(mu), safeqp::ToString(al));
      CHECK(b.Offset(b.D_s) == Approx(0.0).margin(1e-15));  // zero at the margin
      for (double dist : {0.05, 0.3, 0.45, 0.5, 0.6, 1.0, 3.0}) {
        CAPTURE(dist);
        const double V = RefMu(b, dist - b.D_s);
        CHECK(b.Offset(dist) == Approx(RefAlpha(b, V - 1.0 / b.D_s)).epsilon(1e-13));
        // d Offset / d dist = alpha'(V - mu0) mu'(dist - D_s) < 0.
        const double dO = Diff([&](double x) { return b.Offset(x); }, dist, 1e-6);
        const double ref = RefAlphaPrime(b, V - 1.0 / b.D_s) * RefMuPrime(b, dist - b.D_s);
        CHECK(dO == Approx(ref).epsilon(1e-6));
        CHECK(dO < 0.0);
      }
    }
  }
  // By hand, exponential mu and cubic alpha (D_s = 0.5, k = 3, c = 0.75, c3 = 0.5)
  // at dist = 0.5 + ln(2)/3: V = exp(-ln 2)/0.5 = 1, r = 1 - 2 = -1, alpha = -0.75 - 0.5.
  const BarrierParams b = Make(MuFamily::kExponential, 3.0, AlphaFamily::kCubic, 0.75, 0.5);
  CHECK(b.Offset(0.5 + std::log(2.0) / 3.0) == Approx(-1.25).epsilon(1e-14));
  // Inverse mu and linear alpha: the paper's c (1/dist - 1/D_s) = 0.75 (1/0.25 - 2) = 1.5.
  const BarrierParams p = Make(MuFamily::kInverse, 3.0, AlphaFamily::kLinear, 0.75, 0.0);
  CHECK(p.Offset(0.25) == Approx(1.5).epsilon(1e-14));
}

TEST_CASE("Family names are the scenario file's words", "[barrier]") {
  CHECK(std::string(safeqp::ToString(MuFamily::kInverse)) == "inverse");
  CHECK(std::string(safeqp::ToString(MuFamily::kExponential)) == "exponential");
  CHECK(std::string(safeqp::ToString(AlphaFamily::kLinear)) == "linear");
  CHECK(std::string(safeqp::ToString(AlphaFamily::kCubic)) == "cubic");
}

TEST_CASE("Barrier validation names each field out of range", "[barrier]") {
  auto paths = [](const BarrierParams& b) {
    std::string out;
    for (const auto& p : b.Validate()) out += p.path + ";";
    return out;
  };
  BarrierParams ok = Make(MuFamily::kExponential, 2.0, AlphaFamily::kCubic, 1.0, 0.0);
  CHECK(paths(ok).empty());
  BarrierParams b = ok;
  b.mu_k = 0.0;
  CHECK(paths(b) == "mu.k;");
  b = ok;
  b.alpha_c3 = -1.0;
  CHECK(paths(b) == "alpha_V.c3;");
  b = ok;
  b.D_s = b.D;
  CHECK(paths(b) == "D_s;");
  b = ok;
  b.alpha_c = std::nan("");
  CHECK(paths(b) == "alpha_V.c;");
  // Family-only fields are not checked for the other family.
  b = ok;
  b.mu = MuFamily::kInverse;
  b.mu_k = -1.0;
  b.alpha = AlphaFamily::kLinear;
  b.alpha_c3 = -1.0;
  CHECK(paths(b).empty());
}
