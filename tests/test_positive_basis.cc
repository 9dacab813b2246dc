// Positive bases A^r (core/positive_basis.h): the conditions of SPEC section 3
// ([eq.condition.Api], [eq.condition.J]) on the paper's odd polygons, the
// 3-D Fibonacci lattice, and bases built to violate one condition each.
#include <Eigen/Dense>
#include <catch2/catch.hpp>
#include <cmath>
#include <string>
#include <vector>

#include "safeqp/core/positive_basis.h"

namespace {

using safeqp::BasisCheck;
using safeqp::CheckPositiveBasis;
using safeqp::FibonacciSphereBasis;
using safeqp::LargestValidCA;
using safeqp::PositiveBasis;
using safeqp::RegularPolygonBasis;
using safeqp::StrictlyInCone;

constexpr double kPi = 3.14159265358979323846;

bool AnyFailureMentions(const BasisCheck& c, const std::string& word) {
  for (const std::string& f : c.failures) {
    if (f.find(word) != std::string::npos) return true;
  }
  return false;
}

std::string Failures(const BasisCheck& c) {
  std::string s;
  for (const std::string& f : c.failures) s += f + "\n";
  return s;
}

}  // namespace

TEST_CASE("Odd regular polygons are positive bases with c_A = cos(2 pi / n_p)", "[basis]") {
  for (int n_p : {5, 7, 11, 21}) {
    INFO("n_p = " << n_p);
    const PositiveBasis b = RegularPolygonBasis(n_p);
    REQUIRE(b.rows.rows() == n_p);
    REQUIRE(b.rows.cols() == 2);
    CHECK(b.c_A == Approx(std::cos(2.0 * kPi / n_p)).epsilon(1e-15));
    // Row k (1-based) points at angle 2 pi k / n_p.
    for (int k = 1; k <= n_p; ++k) {
      CHECK(b.rows(k - 1, 0) == Approx(std::cos(2.0 * kPi * k / n_p)).margin(1e-15));
      CHECK(b.rows(k - 1, 1) == Approx(std::sin(2.0 * kPi * k / n_p)).margin(1e-15));
    }
    const BasisCheck c = CheckPositiveBasis(b.rows, b.c_A);
    INFO(Failures(c));
    CHECK(c.ok);
    CHECK(c.failures.empty());
    CHECK(c.max_row_norm_error < 1e-15);
    // Two rows of an odd polygon are never parallel: |det| >= sin(pi / n_p)
    // (the closest pair to antiparallel is (n_p - 1)/2 steps apart).
    CHECK(c.min_subset_det >= std::sin(kPi / n_p) * (1.0 - 1e-12));
    CHECK(c.min_card_J >= 2);
    CHECK(c.directions_failed == 0);
  }
}

TEST_CASE("LargestValidCA of an odd polygon is cos(2 pi / n_p)", "[basis]") {
  // Closed form: for u along row k, u is strictly inside the cone of J(u) only
  // once both neighbours k +- 1 (at A u = cos(2 pi/n_p)) are in J(u); every
  // other direction needs less.
  for (int n_p : {5, 7, 11, 21}) {
    INFO("n_p = " << n_p);
    CHECK(LargestValidCA(RegularPolygonBasis(n_p).rows) ==
          Approx(std::cos(2.0 * kPi / n_p)).margin(1e-6));
  }
}

TEST_CASE("An even polygon fails the independence condition", "[basis]") {
  for (int n_p : {6, 8}) {
    INFO("n_p = " << n_p);
    const PositiveBasis b = RegularPolygonBasis(n_p);
    const BasisCheck c = CheckPositiveBasis(b.rows, b.c_A);
    CHECK_FALSE(c.ok);
    CHECK(c.min_subset_det < 1e-9);  // antiparallel rows k and k + n_p/2
    CHECK(AnyFailureMentions(c, "linearly dependent"));
  }
}

TEST_CASE("A polygon with c_A above cos(2 pi / n_p) fails the covering condition", "[basis]") {
  const PositiveBasis b = RegularPolygonBasis(11);
  const BasisCheck c = CheckPositiveBasis(b.rows, b.c_A + 0.02);
  CHECK_FALSE(c.ok);
  CHECK(c.directions_failed > 0);
  CHECK(c.worst_direction.size() == 2);
  CHECK(AnyFailureMentions(c, "strictly positive combinations"));
  // Just below the limit it passes.
  CHECK(CheckPositiveBasis(b.rows, b.c_A - 1e-9).ok);
}

TEST_CASE("A basis with non-unit rows fails the unit-row condition", "[basis]") {
  PositiveBasis b = RegularPolygonBasis(7);
  b.rows.row(3) *= 1.1;
  const BasisCheck c = CheckPositiveBasis(b.rows, b.c_A);
  CHECK_FALSE(c.ok);
  CHECK(c.max_row_norm_error == Approx(0.1).epsilon(1e-9));
  CHECK(AnyFailureMentions(c, "unit vectors"));
}

TEST_CASE("A c_A outside (0, 1) and too few rows are reported", "[basis]") {
  const PositiveBasis b = RegularPolygonBasis(5);
  CHECK_FALSE(CheckPositiveBasis(b.rows, 0.0).ok);
  CHECK_FALSE(CheckPositiveBasis(b.rows, 1.0).ok);
  Eigen::MatrixXd two(2, 2);
  two << 1, 0, 0, 1;
  CHECK_FALSE(CheckPositiveBasis(two, 0.5).ok);
  CHECK(LargestValidCA(two) == 0.0);
}

TEST_CASE("Fibonacci sphere bases pass the 3-D conditions", "[basis]") {
  // Every n_p from 13 to 40 (odd ones used to have three exactly dependent
  // rows through the lattice's point symmetry), and a few larger ones.
  std::vector<int> sizes;
  for (int n_p = 13; n_p <= 40; ++n_p) sizes.push_back(n_p);
  for (int n_p : {50, 64, 101}) sizes.push_back(n_p);
  for (int n_p : sizes) {
    INFO("n_p = " << n_p);
    const PositiveBasis b = FibonacciSphereBasis(n_p);
    REQUIRE(b.rows.rows() == n_p);
    REQUIRE(b.rows.cols() == 3);
    CHECK(b.c_A > 0.0);
    CHECK(b.c_A < 1.0);
    for (int k = 0; k < n_p; ++k) CHECK(b.rows.row(k).norm() == Approx(1.0).epsilon(1e-14));
    const BasisCheck c = CheckPositiveBasis(b.rows, b.c_A);
    INFO(Failures(c));
    CHECK(c.ok);
    CHECK(c.min_card_J >= 3);
    CHECK(c.min_subset_det > 1e-9);
  }
}

TEST_CASE("Hand-made bad 3-D bases fail", "[basis]") {
  SECTION("the octahedron +-e_i has antiparallel, hence dependent, rows") {
    Eigen::MatrixXd A(6, 3);
    A << 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1;
    const BasisCheck c = CheckPositiveBasis(A, 0.5);
    CHECK_FALSE(c.ok);
    CHECK(AnyFailureMentions(c, "linearly dependent"));
  }
  SECTION("rows in one hemisphere do not cover the other") {
    const PositiveBasis full = FibonacciSphereBasis(40);
    Eigen::MatrixXd A(0, 3);
    for (int k = 0; k < full.rows.rows(); ++k) {
      if (full.rows(k, 2) > 0.05) {
        A.conservativeResize(A.rows() + 1, 3);
        A.row(A.rows() - 1) = full.rows.row(k);
      }
    }
    REQUIRE(A.rows() >= 4);
    const BasisCheck c = CheckPositiveBasis(A, 0.3);
    CHECK_FALSE(c.ok);
    CHECK(c.directions_failed > 0);
    REQUIRE(c.worst_direction.size() == 3);
    CHECK(LargestValidCA(A) == 0.0);
  }
}

TEST_CASE("StrictlyInCone accepts interior directions only", "[basis]") {
  const double s = 1.0 / std::sqrt(1.01);
  Eigen::MatrixXd S(2, 2);
  S << s, 0.1 * s, s, -0.1 * s;
  CHECK(StrictlyInCone(Eigen::Vector2d(1, 0), S));
  CHECK(StrictlyInCone(Eigen::Vector2d(5, 0.2), S));            // scale does not matter
  CHECK_FALSE(StrictlyInCone(Eigen::Vector2d(s, 0.1 * s), S));  // on a boundary ray
  CHECK_FALSE(StrictlyInCone(Eigen::Vector2d(0, 1), S));        // outside
  CHECK_FALSE(StrictlyInCone(Eigen::Vector2d(-1, 0), S));       // opposite
  CHECK_FALSE(StrictlyInCone(Eigen::Vector2d(1, 0), Eigen::MatrixXd(0, 2)));

  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  CHECK(StrictlyInCone(Eigen::Vector3d(1, 1, 1).normalized(), I));
  CHECK(StrictlyInCone(Eigen::Vector3d(1, 2, 3), I));
  CHECK_FALSE(StrictlyInCone(Eigen::Vector3d(1, 0, 0), I));   // on a face
  CHECK_FALSE(StrictlyInCone(Eigen::Vector3d(1, 1, -1), I));  // outside
  // More rows than the dimension: u = e_x is interior to {e_x +- e_y, e_x +- e_z}.
  Eigen::MatrixXd S4(4, 3);
  S4 << 1, 1, 0, 1, -1, 0, 1, 0, 1, 1, 0, -1;
  S4.rowwise().normalize();
  CHECK(StrictlyInCone(Eigen::Vector3d(1, 0, 0), S4));
  CHECK_FALSE(StrictlyInCone(Eigen::Vector3d(0, 1, 0), S4));
}
