#include "safeqp/core/actuation.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cassert>
#include <cmath>
#include <random>
#include <sstream>
#include <unsupported/Eigen/MatrixFunctions>

namespace safeqp {

namespace {

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

class IdealModel final : public ActuationModel {
 public:
  explicit IdealModel(int dim) : dim_(dim) {}
  const char* kind() const override { return ToString(ActuationSpec::Type::kIdeal); }
  int dim() const override { return dim_; }
  int state_dim() const override { return 0; }
  void Output(const double*, const double* v_star, double* v) const override {
    for (int a = 0; a < dim_; ++a) v[a] = v_star[a];
  }
  void SteadyState(const double*, double*) const override {}
  std::unique_ptr<ActuationStepper> Discretize(double dt) const override {
    struct Stepper final : ActuationStepper {
      int n;
      double dt;
      void Step(double* p, double*, const double* v_star) const override {
        for (int a = 0; a < n; ++a) p[a] += dt * v_star[a];
      }
    };
    auto s = std::make_unique<Stepper>();
    s->n = dim_;
    s->dt = dt;
    return s;
  }

 private:
  int dim_;
};

// x_{k+1} = Phi x_k for x = [p; z; v*]; p rows: p + Ppz z + Ppu v*; z rows: Pzz z + Pzu v*.
class LinearStepper final : public ActuationStepper {
 public:
  LinearStepper(const RowMatrix& phi, int n, int nz)
      : n_(n), nz_(nz), height_(n + nz), cols_(phi.block(0, n, n + nz, nz + n)) {
    assert(nz <= kMaxState && "ValidateLinear limits models to 64 states");
    assert(n <= kMaxDimension);
  }
  // Row i of [dp; z'] = sum_c M_ic x_c over x = (z, v*), c ascending: every
  // row sums its terms in that order (as a dot product per row would), and
  // the rows advance together, one column at a time, which the compiler
  // vectorises across rows.
  void Step(double* p, double* z, const double* v_star) const override {
    double s[kMaxState + kMaxDimension];
    accumulate_(cols_.data(), height_, nz_, n_, z, v_star, s);
    for (int i = 0; i < n_; ++i) p[i] += s[i];
    for (int i = 0; i < nz_; ++i) z[i] = s[n_ + i];
  }
  static constexpr int kMaxState = 64;
  static constexpr int kMaxDimension = 3;

 private:
  // s = M (z, v*) column by column; H > 0: the height h fixed at compile
  // time (unrolled across rows), H = 0: any height.
  using Accumulate = void (*)(const double* col, int h, int nz, int n, const double* z,
                              const double* v_star, double* s);
  template <int H>
  static void AccumulateColumns(const double* col, int h, int nz, int n, const double* z,
                                const double* v_star, double* out) {
    const int rows = H > 0 ? H : h;
    double s[H > 0 ? H : kMaxState + kMaxDimension];  // local: no aliasing with col
    for (int i = 0; i < rows; ++i) s[i] = 0.0;
    for (int c = 0; c < nz; ++c, col += rows) {
      const double x = z[c];
      for (int i = 0; i < rows; ++i) s[i] += col[i] * x;
    }
    for (int c = 0; c < n; ++c, col += rows) {
      const double x = v_star[c];
      for (int i = 0; i < rows; ++i) s[i] += col[i] * x;
    }
    for (int i = 0; i < rows; ++i) out[i] = s[i];
  }
  static Accumulate AccumulateFor(int h) {
    switch (h) {
      case 2:
        return AccumulateColumns<2>;
      case 3:
        return AccumulateColumns<3>;
      case 4:
        return AccumulateColumns<4>;
      case 5:
        return AccumulateColumns<5>;
      case 6:
        return AccumulateColumns<6>;
      case 8:
        return AccumulateColumns<8>;
      case 10:
        return AccumulateColumns<10>;
      case 11:
        return AccumulateColumns<11>;
      case 12:
        return AccumulateColumns<12>;
      default:
        return AccumulateColumns<0>;
    }
  }

  int n_, nz_, height_;
  Accumulate accumulate_ = AccumulateFor(height_);
  // (n + nz) x (nz + n), column-major: column c multiplies z_c (c < nz) or v*_(c - nz).
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor> cols_;
};

class LinearModel final : public ActuationModel {
 public:
  LinearModel(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& C,
              const char* kind)
      : A_(A), B_(B), C_(C), kind_(kind) {}
  const char* kind() const override { return kind_; }
  int dim() const override { return static_cast<int>(C_.rows()); }
  int state_dim() const override { return static_cast<int>(A_.rows()); }
  void Output(const double* z, const double*, double* v) const override {
    const int n = dim(), nz = state_dim();
    for (int i = 0; i < n; ++i) {
      double s = 0.0;
      for (int c = 0; c < nz; ++c) s += C_(i, c) * z[c];
      v[i] = s;
    }
  }
  void SteadyState(const double* v0, double* z) const override {
    // z' = 0 with input u: z = -A^{-1} B u; choose u so that C z = v0 when
    // C A^{-1} B is invertible (Assumption 1 makes it -I).
    const int n = dim(), nz = state_dim();
    Eigen::Map<const Eigen::VectorXd> v(v0, n);
    const Eigen::MatrixXd Ainv_B = A_.partialPivLu().solve(B_);
    const Eigen::VectorXd u = (-C_ * Ainv_B).partialPivLu().solve(v);
    Eigen::Map<Eigen::VectorXd>(z, nz) = -Ainv_B * u;
  }
  std::unique_ptr<ActuationStepper> Discretize(double dt) const override {
    const int n = dim(), nz = state_dim();
    Eigen::MatrixXd M = Eigen::MatrixXd::Zero(n + nz + n, n + nz + n);
    M.block(0, n, n, nz) = C_;
    M.block(n, n, nz, nz) = A_;
    M.block(n, n + nz, nz, n) = B_;
    const RowMatrix phi = (M * dt).exp();
    return std::make_unique<LinearStepper>(phi, n, nz);
  }

 private:
  Eigen::MatrixXd A_, B_, C_;
  const char* kind_;
};

class SaturatedLagModel final : public ActuationModel {
 public:
  SaturatedLagModel(const Eigen::VectorXd& tau, const Eigen::VectorXd& vmax,
                    const Eigen::VectorXd& amax)
      : tau_(tau), vmax_(vmax), amax_(amax) {}
  const char* kind() const override { return ToString(ActuationSpec::Type::kSaturatedLag); }
  int dim() const override { return static_cast<int>(tau_.size()); }
  int state_dim() const override { return dim(); }
  void Output(const double* z, const double*, double* v) const override {
    for (int a = 0; a < dim(); ++a) v[a] = z[a];
  }
  void SteadyState(const double* v0, double* z) const override {
    for (int a = 0; a < dim(); ++a) z[a] = std::clamp(v0[a], -vmax_[a], vmax_[a]);
  }
  std::unique_ptr<ActuationStepper> Discretize(double dt) const override {
    struct Stepper final : ActuationStepper {
      const SaturatedLagModel* m;
      double dt;
      void Step(double* p, double* z, const double* v_star) const override {
        const int n = m->dim();
        for (int a = 0; a < n; ++a) {
          // Axes are decoupled: RK4 on (p_a, v_a).
          const double u = std::clamp(v_star[a], -m->vmax_[a], m->vmax_[a]);
          auto f = [&](double v) {
            return std::clamp((u - v) / m->tau_[a], -m->amax_[a], m->amax_[a]);
          };
          const double v0 = z[a];
          const double k1 = f(v0);
          const double k2 = f(v0 + 0.5 * dt * k1);
          const double k3 = f(v0 + 0.5 * dt * k2);
          const double k4 = f(v0 + dt * k3);
          // p' = v: the RK4 stages of p use the stage velocities.
          const double v1 = v0, v2 = v0 + 0.5 * dt * k1, v3 = v0 + 0.5 * dt * k2, v4 = v0 + dt * k3;
          p[a] += dt / 6.0 * (v1 + 2.0 * v2 + 2.0 * v3 + v4);
          z[a] = v0 + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        }
      }
    };
    auto s = std::make_unique<Stepper>();
    s->m = this;
    s->dt = dt;
    return s;
  }

 private:
  Eigen::VectorXd tau_, vmax_, amax_;
};

}  // namespace

std::unique_ptr<ActuationModel> MakeIdealModel(int dim) {
  return std::make_unique<IdealModel>(dim);
}

std::unique_ptr<ActuationModel> MakeLinearModel(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                                                const Eigen::MatrixXd& C, const char* kind) {
  return std::make_unique<LinearModel>(A, B, C,
                                       kind ? kind : ToString(ActuationSpec::Type::kLinear));
}

std::unique_ptr<ActuationModel> MakeFirstOrderModel(const Eigen::VectorXd& tau) {
  const int n = static_cast<int>(tau.size());
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n, n), B = Eigen::MatrixXd::Zero(n, n);
  for (int a = 0; a < n; ++a) {
    A(a, a) = -1.0 / tau[a];
    B(a, a) = 1.0 / tau[a];
  }
  return std::make_unique<LinearModel>(A, B, Eigen::MatrixXd::Identity(n, n),
                                       ToString(ActuationSpec::Type::kFirstOrder));
}

std::unique_ptr<ActuationModel> MakeSaturatedLagModel(const Eigen::VectorXd& tau,
                                                      const Eigen::VectorXd& vmax,
                                                      const Eigen::VectorXd& amax) {
  return std::make_unique<SaturatedLagModel>(tau, vmax, amax);
}

Problems ValidateLinear(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                        const Eigen::MatrixXd& C, int dim) {
  Problems out;
  auto shape = [](const Eigen::MatrixXd& M) {
    return std::to_string(M.rows()) + "x" + std::to_string(M.cols());
  };
  const long nz = A.rows();
  if (nz == 0 || A.cols() != nz) {
    out.push_back({"A", "must be a non-empty square matrix (got " + shape(A) + ")"});
    return out;
  }
  if (nz > 64)
    out.push_back({"A", "at most 64 states are supported (got " + std::to_string(nz) + ")"});
  if (B.rows() != nz || B.cols() != dim) {
    out.push_back({"B", "must be " + std::to_string(nz) + "x" + std::to_string(dim) +
                            " (states x position dimension), got " + shape(B)});
  }
  if (C.rows() != dim || C.cols() != nz) {
    out.push_back({"C", "must be " + std::to_string(dim) + "x" + std::to_string(nz) +
                            " (position dimension x states), got " + shape(C)});
  }
  if (!A.allFinite()) out.push_back({"A", "entries must be finite numbers (found NaN or Inf)"});
  if (!B.allFinite()) out.push_back({"B", "entries must be finite numbers (found NaN or Inf)"});
  if (!C.allFinite()) out.push_back({"C", "entries must be finite numbers (found NaN or Inf)"});
  if (!out.empty()) return out;
  const Eigen::VectorXcd ev = A.eigenvalues();
  int worst = 0;
  for (int i = 1; i < ev.size(); ++i) {
    if (ev[i].real() > ev[worst].real()) worst = i;
  }
  if (ev[worst].real() >= 0.0) {
    std::ostringstream os;
    os << "not Hurwitz (eigenvalue " << ev[worst].real() << (ev[worst].imag() >= 0 ? "+" : "")
       << ev[worst].imag() << "i has real part >= 0)";
    out.push_back({"A", os.str()});
  }
  return out;
}

double DcGainResidual(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                      const Eigen::MatrixXd& C) {
  const Eigen::MatrixXd G = C * A.partialPivLu().solve(B);
  const Eigen::MatrixXd R = Eigen::MatrixXd::Identity(G.rows(), G.cols()) + G;
  return R.jacobiSvd().singularValues()(0);
}

int ActuationSpec::StateDim() const {
  switch (type) {
    case Type::kIdeal:
      return 0;
    case Type::kLinear:
      return static_cast<int>(A.rows());
    case Type::kFirstOrder:
    case Type::kSaturatedLag:
      return static_cast<int>(tau.size());
  }
  return 0;
}

const EnumNames<ActuationSpec::Type>& ActuationTypeNames() {
  using T = ActuationSpec::Type;
  static const EnumNames<T> names = {{"ideal", T::kIdeal},
                                     {"linear", T::kLinear},
                                     {"first_order", T::kFirstOrder},
                                     {"saturated_lag", T::kSaturatedLag}};
  return names;
}

const char* ToString(ActuationSpec::Type t) { return EnumToString(ActuationTypeNames(), t); }

std::uint64_t MixSeed(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

namespace {

// Standard normal variates by Box-Muller from mt19937_64's fully specified stream.
class Normal {
 public:
  explicit Normal(std::uint64_t seed) : rng_(seed) {}
  double operator()() {
    constexpr double kScale = 1.0 / 9007199254740992.0;  // 2^-53
    const double u1 = (static_cast<double>(rng_() >> 11) + 0.5) * kScale;
    const double u2 = static_cast<double>(rng_() >> 11) * kScale;
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }

 private:
  std::mt19937_64 rng_;
};

void CheckPositiveVector(const Eigen::VectorXd& v, int dim, const std::string& path,
                         Problems* out) {
  if (v.size() != dim) {
    out->push_back({path, "must have " + std::to_string(dim) + " entries (one per axis); got " +
                              std::to_string(v.size())});
  } else if (!v.allFinite() || (v.array() <= 0).any()) {
    out->push_back({path, "entries must be finite numbers > 0"});
  }
}

}  // namespace

Problems ActuationSpec::Validate(int dim) const {
  Problems out;
  if (!std::isfinite(time_scale_sigma) || time_scale_sigma < 0) {
    out.push_back({"uncertainty.time_scale_sigma", "must be a finite number >= 0"});
  }
  if (!std::isfinite(gain_sigma) || gain_sigma < 0) {
    out.push_back({"uncertainty.gain_sigma", "must be a finite number >= 0"});
  }
  if (type == Type::kIdeal && time_scale_sigma > 0) {
    out.push_back({"uncertainty.time_scale_sigma",
                   "an ideal model has no time scale; "
                   "use linear, first_order or saturated_lag"});
  }
  if ((type == Type::kIdeal || type == Type::kSaturatedLag) && gain_sigma > 0) {
    out.push_back({"uncertainty.gain_sigma", "applies to linear and first_order models only"});
  }
  switch (type) {
    case Type::kIdeal:
      break;
    case Type::kLinear: {
      Problems lp = ValidateLinear(A, B, C, dim);
      out.insert(out.end(), lp.begin(), lp.end());
      if (lp.empty()) {
        const double r = DcGainResidual(A, B, C);
        if (!(r <= dc_gain_tolerance)) {
          std::ostringstream os;
          os << "fails Assumption 1: |I + C A^-1 B| = " << r << " exceeds dc_gain_tolerance "
             << dc_gain_tolerance << " (the DC gain from v* to v must be the identity)";
          if (allow_unverified) os << "; accepted because allow_unverified is set";
          out.push_back({"C", os.str(), allow_unverified});
        }
      }
      break;
    }
    case Type::kFirstOrder:
      CheckPositiveVector(tau, dim, "tau", &out);
      break;
    case Type::kSaturatedLag:
      CheckPositiveVector(tau, dim, "tau", &out);
      CheckPositiveVector(vmax, dim, "vmax", &out);
      CheckPositiveVector(amax, dim, "amax", &out);
      break;
  }
  return out;
}

bool ActuationSpec::SameModel(const ActuationSpec& o) const {
  auto same = [](const auto& x, const auto& y) {
    return x.rows() == y.rows() && x.cols() == y.cols() && x == y;
  };
  return type == o.type && time_scale_sigma == o.time_scale_sigma && gain_sigma == o.gain_sigma &&
         same(A, o.A) && same(B, o.B) && same(C, o.C) && same(tau, o.tau) && same(vmax, o.vmax) &&
         same(amax, o.amax);
}

std::unique_ptr<ActuationModel> ActuationSpec::Build(int dim, std::uint64_t seed) const {
  Normal normal(seed);
  // Draw both factors unconditionally so each agent's stream does not depend
  // on which uncertainties are switched on.
  const double e_time = normal();
  const double e_gain = normal();
  const double s = std::exp(time_scale_sigma * e_time);
  const double g = 1.0 + gain_sigma * e_gain;
  switch (type) {
    case Type::kIdeal:
      return MakeIdealModel(dim);
    case Type::kLinear:
      return MakeLinearModel(A / s, B * (g / s), C);
    case Type::kFirstOrder: {
      if (g == 1.0) return MakeFirstOrderModel(tau * s);
      const int n = static_cast<int>(tau.size());
      Eigen::MatrixXd Af = Eigen::MatrixXd::Zero(n, n), Bf = Eigen::MatrixXd::Zero(n, n);
      for (int a = 0; a < n; ++a) {
        Af(a, a) = -1.0 / (tau[a] * s);
        Bf(a, a) = g / (tau[a] * s);
      }
      return MakeLinearModel(Af, Bf, Eigen::MatrixXd::Identity(n, n),
                             ToString(ActuationSpec::Type::kFirstOrder));
    }
    case Type::kSaturatedLag:
      return MakeSaturatedLagModel(tau * s, vmax, amax / s);
  }
  return MakeIdealModel(dim);
}

void CrazyflieModel(Eigen::MatrixXd* A, Eigen::MatrixXd* B, Eigen::MatrixXd* C) {
  A->setZero(8, 8);
  B->setZero(8, 2);
  C->setZero(2, 8);
  const double blocks[4][2] = {{-1.58, 2.92}, {-2.68, 7.18}, {-2.56, 6.86}, {-2.14, 3.71}};
  for (int i = 0; i < 4; ++i) {
    (*A)(2 * i, 2 * i) = blocks[i][0];
    (*A)(2 * i, 2 * i + 1) = blocks[i][1];
    (*A)(2 * i + 1, 2 * i) = -blocks[i][1];
    (*A)(2 * i + 1, 2 * i + 1) = blocks[i][0];
  }
  // B^T = [B11^T B21^T 0 0; 0 0 B32^T B42^T].
  (*B)(0, 0) = 1.65, (*B)(1, 0) = 0.65, (*B)(2, 0) = 1.5, (*B)(3, 0) = 0.92;
  (*B)(4, 1) = 1.58, (*B)(5, 1) = 0.84, (*B)(6, 1) = 1.51, (*B)(7, 1) = -2.29;
  // C = [C11 0 C13 0; 0 C22 0 C24].
  (*C)(0, 0) = 0.78, (*C)(0, 1) = -1.98, (*C)(0, 4) = 2.13, (*C)(0, 5) = 2.41;
  (*C)(1, 2) = -2.2, (*C)(1, 3) = -2.82, (*C)(1, 6) = -1.51, (*C)(1, 7) = -0.99;
}

}  // namespace safeqp
