// Feasible sets in v*-space (core/filter_map.h) against a brute-force oracle:
//   - ClipHalfPlanes: the polygon {v : a_k . v <= c_k, |v|_inf <= box} is
//     found by vertex enumeration (every intersection of two of the lines,
//     box sides included, that satisfies every half-plane), its area by the
//     shoelace formula of their convex hull, and membership by sampling;
//   - ComputeFeasibleSet: the rows are rebuilt here from the formulas of
//     SPEC section 3 (conventional: -phat_j^T v + a^o_j <= 0; RP:
//     -phat_j^T v + a^s_j d <= 0; RPRF: A^r_k v + a^r_k d <= 0 with
//     a^r_k = max_j phi_kj), not from the filters' row builders, and the
//     polygon of the oracle is compared with the one returned.
// Random configurations come from fixed-seed std::mt19937_64 generators.
#include <algorithm>
#include <array>
#include <catch2/catch.hpp>
#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include "safeqp/core/filter_map.h"
#include "safeqp/core/safety_filter.h"

namespace {

using safeqp::FeasibleSet;
using safeqp::FilterParams;
using safeqp::FilterStatus;
using safeqp::FilterType;
using safeqp::SafetyFilter;
using Plane = std::array<double, 3>;
using Point = std::array<double, 2>;

constexpr double kPi = 3.14159265358979323846;

std::vector<Plane> WithBox(std::vector<Plane> planes, double box) {
  planes.push_back({1.0, 0.0, box});
  planes.push_back({-1.0, 0.0, box});
  planes.push_back({0.0, 1.0, box});
  planes.push_back({0.0, -1.0, box});
  return planes;
}

double Violation(const Plane& pl, const Point& v) {
  return (pl[0] * v[0] + pl[1] * v[1] - pl[2]) / std::hypot(pl[0], pl[1]);
}

// Vertex enumeration: the vertices of {a . v <= c for every plane} (bounded by the box).
std::vector<Point> OracleVertices(const std::vector<Plane>& planes, double box) {
  const std::vector<Plane> all = WithBox(planes, box);
  const double tol = 1e-9 * std::max(box, 1.0);
  std::vector<Point> out;
  for (size_t i = 0; i < all.size(); ++i) {
    for (size_t j = i + 1; j < all.size(); ++j) {
      const double det = all[i][0] * all[j][1] - all[i][1] * all[j][0];
      if (std::fabs(det) < 1e-12) continue;
      const Point v = {(all[i][2] * all[j][1] - all[i][1] * all[j][2]) / det,
                       (all[i][0] * all[j][2] - all[i][2] * all[j][0]) / det};
      bool feasible = true;
      for (const Plane& pl : all) feasible = feasible && Violation(pl, v) <= tol;
      if (!feasible) continue;
      bool seen = false;
      for (const Point& w : out) seen = seen || std::hypot(w[0] - v[0], w[1] - v[1]) < tol;
      if (!seen) out.push_back(v);
    }
  }
  // Order by angle about the centroid (the set is convex).
  Point c = {0.0, 0.0};
  for (const Point& v : out) c = {c[0] + v[0] / out.size(), c[1] + v[1] / out.size()};
  std::sort(out.begin(), out.end(), [&](const Point& a, const Point& b) {
    return std::atan2(a[1] - c[1], a[0] - c[0]) < std::atan2(b[1] - c[1], b[0] - c[0]);
  });
  return out;
}

double SignedArea(const std::vector<Point>& poly) {
  double s = 0.0;
  for (size_t i = 0; i < poly.size(); ++i) {
    const Point& a = poly[i];
    const Point& b = poly[(i + 1) % poly.size()];
    s += a[0] * b[1] - a[1] * b[0];
  }
  return 0.5 * s;
}

// Point in a convex polygon given in counter-clockwise order.
bool InsideConvex(const std::vector<Point>& poly, const Point& v) {
  if (poly.size() < 3) return false;
  for (size_t i = 0; i < poly.size(); ++i) {
    const Point& a = poly[i];
    const Point& b = poly[(i + 1) % poly.size()];
    if ((b[0] - a[0]) * (v[1] - a[1]) - (b[1] - a[1]) * (v[0] - a[0]) < 0.0) return false;
  }
  return true;
}

// The clipped polygon equals the oracle's: same area, every returned vertex
// feasible and a vertex of the oracle, every oracle vertex returned.
void CheckSamePolygon(const std::vector<Point>& got, const std::vector<Plane>& planes, double box) {
  const std::vector<Point> ref = OracleVertices(planes, box);
  const double tol = 1e-8 * std::max(box, 1.0);
  if (ref.size() < 3) {
    // Empty (or degenerate: a point or a segment, zero area).
    CHECK(std::fabs(SignedArea(got)) <= tol * box);
    return;
  }
  REQUIRE(got.size() >= 3);
  CHECK(SignedArea(got) == Approx(SignedArea(ref)).epsilon(1e-9).margin(tol * box));
  CHECK(SignedArea(got) > 0.0);  // counter-clockwise, like the starting square
  for (const Point& v : got) {
    bool match = false;
    for (const Point& w : ref) match = match || std::hypot(w[0] - v[0], w[1] - v[1]) < tol;
    CAPTURE(v[0], v[1]);
    CHECK(match);
  }
  for (const Point& w : ref) {
    bool match = false;
    for (const Point& v : got) match = match || std::hypot(w[0] - v[0], w[1] - v[1]) < tol;
    CAPTURE(w[0], w[1]);
    CHECK(match);
  }
}

}  // namespace

TEST_CASE("ClipHalfPlanes of no plane is the box, counter-clockwise", "[filter_map]") {
  const std::vector<Point> sq = safeqp::ClipHalfPlanes({}, 2.0);
  REQUIRE(sq.size() == 4);
  CHECK(SignedArea(sq) == Approx(16.0));
  CheckSamePolygon(sq, {}, 2.0);
}

TEST_CASE("ClipHalfPlanes of a triangle and of an empty set, by hand", "[filter_map]") {
  // x >= 0, y >= 0, x + y <= 1 inside the box of half-width 3: area 1/2.
  const std::vector<Plane> tri = {{-1.0, 0.0, 0.0}, {0.0, -1.0, 0.0}, {1.0, 1.0, 1.0}};
  const std::vector<Point> got = safeqp::ClipHalfPlanes(tri, 3.0);
  CHECK(SignedArea(got) == Approx(0.5));
  CheckSamePolygon(got, tri, 3.0);
  // x <= -1 and x >= 1: empty.
  CHECK(safeqp::ClipHalfPlanes({{1.0, 0.0, -1.0}, {-1.0, 0.0, -1.0}}, 3.0).empty());
  // A plane that cuts the box away entirely: x >= 4 with box 3.
  CHECK(safeqp::ClipHalfPlanes({{-1.0, 0.0, -4.0}}, 3.0).empty());
}

TEST_CASE("ClipHalfPlanes equals vertex enumeration on random half-planes", "[filter_map]") {
  std::mt19937_64 rng(1601);
  std::uniform_real_distribution<double> ang(0.0, 2.0 * kPi), off(-1.5, 2.5), cnt(1.0, 7.0);
  int empty = 0, nonempty = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const int k = static_cast<int>(cnt(rng));
    const double box = 1.0 + 0.5 * (trial % 4);
    std::vector<Plane> planes;
    for (int i = 0; i < k; ++i) {
      const double t = ang(rng);
      const double scale = 0.1 + 3.0 * std::fabs(std::sin(t * 7.0));  // rows of any scale
      planes.push_back({scale * std::cos(t), scale * std::sin(t), scale * off(rng)});
    }
    CAPTURE(trial);
    const std::vector<Point> got = safeqp::ClipHalfPlanes(planes, box);
    CheckSamePolygon(got, planes, box);
    (got.empty() ? empty : nonempty)++;
    // Membership by sampling, away from the lines.
    std::uniform_real_distribution<double> u(-box, box);
    for (int s = 0; s < 50; ++s) {
      const Point v = {u(rng), u(rng)};
      double worst = -1e300, nearest = 1e300;
      for (const Plane& pl : planes) {
        worst = std::max(worst, Violation(pl, v));
        nearest = std::min(nearest, std::fabs(Violation(pl, v)));
      }
      if (nearest < 1e-9) continue;
      CHECK(InsideConvex(got, v) == (planes.empty() || worst < 0.0));
    }
  }
  // The draws cover both outcomes.
  CHECK(empty > 20);
  CHECK(nonempty > 20);
}

namespace {

FilterParams Params(FilterType type) {
  FilterParams p;
  p.type = type;
  p.barrier.D = 0.6;
  p.barrier.D_s = 0.65;
  p.barrier.alpha_c = 0.75;
  p.delta = 100.0;
  p.n_p = 11;
  p.c_K = 1.0;
  p.c_P = 2.0 * std::sqrt(2.0);
  return p;
}

// The rows of SPEC section 3 at d (conventional: d unused) as half-planes in v.
std::vector<Plane> SpecPlanes(const FilterParams& fp, const Point& p, const std::vector<double>& nb,
                              double d) {
  const int m = static_cast<int>(nb.size() / 2);
  std::vector<Point> phat;
  std::vector<double> a_o;
  for (int j = 0; j < m; ++j) {
    const double dx = p[0] - nb[2 * j], dy = p[1] - nb[2 * j + 1];
    const double dist = std::hypot(dx, dy);
    phat.push_back({dx / dist, dy / dist});
    a_o.push_back(fp.barrier.alpha_c * (1.0 / dist - 1.0 / fp.barrier.D_s));
  }
  std::vector<Plane> out;
  if (fp.type == FilterType::kConventional) {
    for (int j = 0; j < m; ++j) out.push_back({-phat[j][0], -phat[j][1], -a_o[j]});
  } else if (fp.type == FilterType::kRp) {
    for (int j = 0; j < m; ++j) out.push_back({-phat[j][0], -phat[j][1], -a_o[j] / fp.delta * d});
  } else {
    const double c_A = std::cos(2.0 * kPi / fp.n_p);
    for (int k = 1; k <= fp.n_p; ++k) {
      const Point A = {std::cos(2.0 * kPi * k / fp.n_p), std::sin(2.0 * kPi * k / fp.n_p)};
      double a_r = -1e300;
      for (int j = 0; j < m; ++j) {
        const double a_s = a_o[j] / fp.delta;
        const double K = -(A[0] * phat[j][0] + A[1] * phat[j][1]);
        const double sat = std::min(1.0, std::max(0.0, fp.c_K * (c_A - K)));
        a_r = std::max(a_r, K * a_s - sat * (K * a_s + fp.c_P / fp.delta));
      }
      out.push_back({A[0], A[1], -a_r * d});
    }
  }
  return out;
}

}  // namespace

TEST_CASE("ComputeFeasibleSet is the SPEC rows' polygon at the filter's d, holding v*",
          "[filter_map]") {
  std::mt19937_64 rng(1602);
  std::uniform_real_distribution<double> pos(-1.2, 1.2), vel(-2.0, 2.0);
  std::uniform_int_distribution<int> count(1, 4);
  for (FilterType type : {FilterType::kConventional, FilterType::kRp, FilterType::kRprf}) {
    const FilterParams fp = Params(type);
    std::unique_ptr<SafetyFilter> f = SafetyFilter::Create(fp, 2);
    REQUIRE(f != nullptr);
    int ok = 0;
    for (int trial = 0; trial < 60; ++trial) {
      const Point p = {0.0, 0.0};
      std::vector<double> nb;
      const int m = count(rng);
      while (static_cast<int>(nb.size()) < 2 * m) {
        const double x = pos(rng), y = pos(rng);
        if (std::hypot(x, y) < 0.3) continue;  // keep clear of the singular point
        nb.push_back(x);
        nb.push_back(y);
      }
      const std::array<double, 2> v_c = {vel(rng), vel(rng)};
      const double box = 3.0;
      CAPTURE(static_cast<int>(type), trial, m);
      const FeasibleSet fs = safeqp::ComputeFeasibleSet(*f, p, nb, v_c, box);
      const std::vector<Plane> ref = SpecPlanes(fp, p, nb, fs.result.d);
      REQUIRE(fs.lines.size() == ref.size());
      CheckSamePolygon(fs.vertices, ref, box);
      CHECK(fs.vertices == safeqp::ClipHalfPlanes(fs.lines, box));
      if (fs.result.status == FilterStatus::kOk && type != FilterType::kConventional) {
        ++ok;
        // v* satisfies every row at its own d.
        const Point v = {fs.result.v_star[0], fs.result.v_star[1]};
        for (const Plane& pl : ref) CHECK(Violation(pl, v) <= 1e-7);
        // With d > 0 the set has an interior, and v* lies in (or on) the polygon.
        if (fs.result.d > 0.0 && std::max(std::fabs(v[0]), std::fabs(v[1])) < box) {
          double worst = -1e300;
          for (const Plane& pl : WithBox(fs.lines, box)) worst = std::max(worst, Violation(pl, v));
          CHECK(worst <= 1e-7);
        }
      }
    }
    if (type != FilterType::kConventional) CHECK(ok > 10);
  }
}
