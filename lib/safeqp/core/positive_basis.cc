#include "safeqp/core/positive_basis.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>

#include "safeqp/core/qp_solver.h"

namespace safeqp {

namespace {

constexpr double kPi = 3.14159265358979323846;
// A row with A_k u >= c_A - kMembershipTol counts as a member of J(u): the
// polygon's neighbouring rows sit exactly at c_A for u along a row.
constexpr double kMembershipTol = 1e-12;
constexpr double kConeWeight = 1e-7;

std::vector<Eigen::VectorXd> SampleDirections(const Eigen::MatrixXd& A, int samples) {
  std::vector<Eigen::VectorXd> dirs;
  const int n = static_cast<int>(A.cols());
  if (n == 2) {
    for (int s = 0; s < samples; ++s) {
      const double t = 2.0 * kPi * (s + 0.5) / samples;
      dirs.push_back(Eigen::Vector2d(std::cos(t), std::sin(t)));
    }
    // Every bisector of two rows: where the nearest rows are farthest.
    for (int j = 0; j < A.rows(); ++j) {
      for (int k = j + 1; k < A.rows(); ++k) {
        Eigen::VectorXd b = A.row(j).transpose() + A.row(k).transpose();
        if (b.norm() > 1e-9) dirs.push_back(b.normalized());
        if ((A.row(j) - A.row(k)).norm() > 1e-9) {
          dirs.push_back((A.row(j) - A.row(k)).transpose().normalized());
        }
      }
    }
  } else {
    const double golden = kPi * (3.0 - std::sqrt(5.0));
    for (int s = 0; s < samples; ++s) {
      const double z = 1.0 - (2.0 * s + 1.0) / samples;
      const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
      const double phi = golden * s;
      dirs.push_back(Eigen::Vector3d(r * std::cos(phi), r * std::sin(phi), z));
    }
  }
  for (int k = 0; k < A.rows(); ++k) {
    const double nk = A.row(k).norm();
    if (nk > 0) dirs.push_back(A.row(k).transpose() / nk);
  }
  return dirs;
}

// Smallest A_k u for which u is strictly inside the cone of the rows with
// A_j u >= A_k u (and there are at least n of them); -inf if none.
double DirectionThreshold(const Eigen::MatrixXd& A, const Eigen::VectorXd& u) {
  const int n_p = static_cast<int>(A.rows());
  const int n = static_cast<int>(A.cols());
  Eigen::VectorXd s = A * u;
  std::vector<int> order(n_p);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return s[a] > s[b]; });
  for (int count = n; count <= n_p; ++count) {
    // Take ties together: rows with equal A_k u are in J(u) for the same c_A.
    while (count < n_p && s[order[count]] >= s[order[count - 1]] - kMembershipTol) ++count;
    Eigen::MatrixXd S(count, n);
    for (int i = 0; i < count; ++i) S.row(i) = A.row(order[i]);
    if (StrictlyInCone(u, S)) return s[order[count - 1]];
  }
  return -std::numeric_limits<double>::infinity();
}

}  // namespace

bool StrictlyInCone(const Eigen::VectorXd& u, const Eigen::MatrixXd& S) {
  const int n = static_cast<int>(u.size());
  const int m = static_cast<int>(S.rows());
  if (m == 0 || n > kMaxQpVars) return false;
  // t = u - w sum_k S_k is in cone(S) iff its projection onto the polar cone
  // {x : S x <= 0} is zero (Moreau decomposition).
  Eigen::VectorXd t = u - kConeWeight * S.colwise().sum().transpose();
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> G = S;
  Eigen::VectorXd h = Eigen::VectorXd::Zero(m);
  QpResult r;
  SolveQp(n, m, G.data(), h.data(), t.data(), nullptr, &r);
  if (r.status != QpStatus::kOptimal) return false;
  double norm2 = 0.0;
  for (int i = 0; i < n; ++i) norm2 += r.x[i] * r.x[i];
  return std::sqrt(norm2) <= 1e-10 * std::max(1.0, t.norm());
}

PositiveBasis RegularPolygonBasis(int n_p) {
  PositiveBasis b;
  b.rows.resize(std::max(n_p, 0), 2);
  for (int k = 1; k <= n_p; ++k) {
    const double t = 2.0 * kPi * k / n_p;
    b.rows(k - 1, 0) = std::cos(t);
    b.rows(k - 1, 1) = std::sin(t);
  }
  b.c_A = n_p > 0 ? std::cos(2.0 * kPi / n_p) : 0.0;
  return b;
}

PositiveBasis FibonacciSphereBasis(int n_p) {
  PositiveBasis b;
  b.rows.resize(std::max(n_p, 0), 3);
  const double golden = kPi * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < n_p; ++i) {
    // The jitter of a tenth of the z spacing breaks the lattice's symmetry
    // z_i = -z_{n_p-1-i}: without it, rows i and n_p-1-i sum to a multiple of the
    // middle row for odd n_p (three dependent rows, condition (2) fails).
    const double z = 1.0 - (2.0 * i + 1.0 + 0.1 * std::sin(1.0 + i)) / n_p;
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    // A fixed irrational phase keeps the lattice off the sampling lattice of
    // CheckPositiveBasis.
    const double phi = golden * i + 0.5;
    b.rows.row(i) << r * std::cos(phi), r * std::sin(phi), z;
  }
  // On the directions CheckPositiveBasis samples by default, with a margin
  // for the directions between them.
  b.c_A = 0.95 * LargestValidCA(b.rows);
  return b;
}

double LargestValidCA(const Eigen::MatrixXd& A, int samples) {
  if (A.rows() <= A.cols() || (A.cols() != 2 && A.cols() != 3)) return 0.0;
  double c = 1.0;
  for (const Eigen::VectorXd& u : SampleDirections(A, samples)) {
    c = std::min(c, DirectionThreshold(A, u));
  }
  return (c > 0.0 && c < 1.0) ? c : 0.0;
}

BasisCheck CheckPositiveBasis(const Eigen::MatrixXd& A, double c_A, int samples) {
  BasisCheck out;
  const int n_p = static_cast<int>(A.rows());
  const int n = static_cast<int>(A.cols());
  auto fail = [&](const std::string& s) { out.failures.push_back(s); };
  if (n != 2 && n != 3) {
    fail("dimension must be 2 or 3 (got " + std::to_string(n) + ")");
    return out;
  }
  if (n_p <= n) {
    fail("needs more rows than the dimension (n_p = " + std::to_string(n_p) +
         ", n = " + std::to_string(n) + ")");
    return out;
  }
  if (!A.allFinite()) {
    fail("rows contain a non-finite entry");
    return out;
  }
  if (!(c_A > 0.0 && c_A < 1.0)) {
    std::ostringstream os;
    os << "c_A must be in (0, 1) (got " << c_A << ")";
    fail(os.str());
  }
  for (int k = 0; k < n_p; ++k) {
    out.max_row_norm_error = std::max(out.max_row_norm_error, std::fabs(A.row(k).norm() - 1.0));
  }
  if (out.max_row_norm_error > 1e-9) {
    std::ostringstream os;
    os << "rows must be unit vectors (largest | |A_k| - 1 | = " << out.max_row_norm_error << ")";
    fail(os.str());
  }
  // (2) every n-subset independent.
  out.min_subset_det = 1.0;
  int worst[3] = {0, 1, 2};
  if (n == 2) {
    for (int a = 0; a < n_p; ++a) {
      for (int b = a + 1; b < n_p; ++b) {
        const double d = std::fabs(A(a, 0) * A(b, 1) - A(a, 1) * A(b, 0));
        if (d < out.min_subset_det) {
          out.min_subset_det = d;
          worst[0] = a;
          worst[1] = b;
        }
      }
    }
  } else {
    for (int a = 0; a < n_p; ++a) {
      for (int b = a + 1; b < n_p; ++b) {
        const Eigen::Vector3d ra = A.row(a).transpose();
        const Eigen::Vector3d ab = ra.cross(Eigen::Vector3d(A.row(b).transpose()));
        for (int c = b + 1; c < n_p; ++c) {
          const double d = std::fabs(ab.dot(Eigen::Vector3d(A.row(c).transpose())));
          if (d < out.min_subset_det) {
            out.min_subset_det = d;
            worst[0] = a;
            worst[1] = b;
            worst[2] = c;
          }
        }
      }
    }
  }
  if (out.min_subset_det < 1e-9) {
    std::ostringstream os;
    os << "rows";
    for (int i = 0; i < n; ++i) os << " " << worst[i] + 1;
    os << " are linearly dependent (|det| = " << out.min_subset_det << ")";
    fail(os.str());
  }
  // (3) and (4) over sampled directions.
  out.min_card_J = n_p;
  if (c_A > 0.0 && c_A < 1.0) {
    for (const Eigen::VectorXd& u : SampleDirections(A, samples)) {
      ++out.directions;
      Eigen::VectorXd s = A * u;
      int card = 0;
      for (int k = 0; k < n_p; ++k) card += s[k] >= c_A - kMembershipTol ? 1 : 0;
      out.min_card_J = std::min(out.min_card_J, card);
      bool good = card >= n;
      if (good) {
        Eigen::MatrixXd S(card, n);
        for (int k = 0, i = 0; k < n_p; ++k) {
          if (s[k] >= c_A - kMembershipTol) S.row(i++) = A.row(k);
        }
        good = StrictlyInCone(u, S);
      }
      if (!good) {
        if (out.directions_failed == 0) out.worst_direction = u;
        ++out.directions_failed;
      }
    }
    if (out.min_card_J < n) {
      fail("some direction has fewer than n rows with A_k u >= c_A (card J(u) = " +
           std::to_string(out.min_card_J) + "): lower c_A or add rows");
    }
    if (out.directions_failed > 0) {
      std::ostringstream os;
      os << out.directions_failed << " of " << out.directions
         << " directions are not strictly positive combinations of their J(u), e.g. u = ["
         << out.worst_direction.transpose() << "]";
      fail(os.str());
    }
  }
  out.ok = out.failures.empty();
  return out;
}

}  // namespace safeqp
