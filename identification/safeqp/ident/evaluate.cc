#include "safeqp/ident/evaluate.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>

namespace safeqp::ident {

void ChannelStats::Add(double y, double yhat) {
  sse += (y - yhat) * (y - yhat);
  sum += y;
  sumsq += y * y;
  ++n;
}

double ChannelStats::Fit() const {
  if (n == 0) return std::numeric_limits<double>::quiet_NaN();
  const double var = sumsq - sum * sum / n;
  if (!(var > 1e-300)) return std::numeric_limits<double>::quiet_NaN();
  return 100.0 * (1.0 - std::sqrt(sse) / std::sqrt(var));
}

double ChannelStats::Rmse() const {
  return n ? std::sqrt(sse / n) : std::numeric_limits<double>::quiet_NaN();
}

double GroupFit::MeanFit(bool velocity_signal) const {
  const auto& v = velocity_signal ? velocity : output;
  double s = 0.0;
  for (const ChannelStats& c : v) s += c.Fit();
  return v.empty() ? std::numeric_limits<double>::quiet_NaN() : s / v.size();
}

LinearSimulator::LinearSimulator(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                                 const Eigen::MatrixXd& C, bool position, bool offset,
                                 const Eigen::MatrixXd& D)
    : D_(D),
      nz_(static_cast<int>(A.rows())),
      p_(static_cast<int>(C.rows())),
      m_(static_cast<int>(B.cols())),
      n_(std::max(p_, m_)),
      position_(position),
      offset_(offset) {
  // The core's linear model has as many outputs as inputs: pad B with zero
  // columns or C with zero rows to n = max(p, m) (the padding never moves).
  Eigen::MatrixXd Bn = Eigen::MatrixXd::Zero(nz_, n_), Cn = Eigen::MatrixXd::Zero(n_, nz_);
  Bn.leftCols(m_) = B;
  Cn.topRows(p_) = C;
  model_ = MakeLinearModel(A, Bn, Cn);
}

const ActuationStepper& LinearSimulator::StepperFor(double h) {
  const long long key = std::llround(h * 1e9);
  auto it = steppers_.find(key);
  if (it == steppers_.end()) it = steppers_.emplace(key, model_->Discretize(h)).first;
  return *it->second;
}

Eigen::MatrixXd LinearSimulator::Simulate(const Segment& s, const Eigen::VectorXd& x0,
                                          bool with_input) {
  const int T = s.samples();
  Eigen::MatrixXd y(T, p_);
  Eigen::VectorXd pos = Eigen::VectorXd::Zero(n_), b = Eigen::VectorXd::Zero(n_);
  if (position_) pos.head(p_) = x0.head(p_);
  Eigen::VectorXd z = x0.tail(nz_);
  if (offset_) b.head(p_) = x0.segment(position_ ? p_ : 0, p_);
  Eigen::VectorXd u = Eigen::VectorXd::Zero(n_), v(n_);
  const bool feedthrough = D_.size() > 0 && with_input;
  for (int k = 0; k < T; ++k) {
    if (position_) {
      y.row(k) = pos.head(p_).transpose();
    } else {
      model_->Output(z.data(), u.data(), v.data());
      y.row(k) = (v + b).head(p_).transpose();
      if (feedthrough) y.row(k) += s.u.row(k) * D_.transpose();
    }
    if (k + 1 == T) break;
    if (with_input) u.head(m_) = s.u.row(k).transpose();
    const double h = s.t[k + 1] - s.t[k];
    StepperFor(h).Step(pos.data(), z.data(), u.data());
    pos += h * b;
    if (feedthrough && position_) pos.head(p_) += h * (D_ * u.head(m_));
  }
  return y;
}

Eigen::MatrixXd LinearSimulator::SimulateFitted(const Segment& s, Eigen::VectorXd* x0,
                                                bool increments) {
  const int T = s.samples(), nx = x0_size();
  increments = increments && position_;
  // y = y_u + O x0: y_u from the input with x0 = 0, column j of O from x0 = e_j without input.
  const Eigen::MatrixXd yu = Simulate(s, Eigen::VectorXd::Zero(nx), true);
  std::vector<Eigen::MatrixXd> yj(nx);
  for (int j = 0; j < nx; ++j) yj[j] = Simulate(s, Eigen::VectorXd::Unit(nx, j), false);
  // Criterion rows: samples, or increments (y_k+1 - y_k) / h_k.
  const int rows = increments ? T - 1 : T;
  auto crit = [&](const Eigen::MatrixXd& y, int k) -> Eigen::VectorXd {
    if (!increments) return y.row(k).transpose();
    return (y.row(k + 1) - y.row(k)).transpose() / (s.t[k + 1] - s.t[k]);
  };
  Eigen::MatrixXd O(rows * p_, nx);
  Eigen::VectorXd r(rows * p_);
  for (int k = 0; k < rows; ++k) {
    for (int j = 0; j < nx; ++j) O.block(k * p_, j, p_, 1) = crit(yj[j], k);
    r.segment(k * p_, p_) = crit(s.y, k) - crit(yu, k);
  }
  *x0 = O.completeOrthogonalDecomposition().solve(r);
  Eigen::MatrixXd y = yu;
  for (int j = 0; j < nx; ++j) y += (*x0)[j] * yj[j];
  if (increments) {
    // p0 does not enter the criterion; place the simulation on the measured mean position.
    const Eigen::RowVectorXd shift = (s.y - y).colwise().mean();
    y.rowwise() += shift;
    x0->head(p_) += shift.transpose();
  }
  return y;
}

Evaluation EvaluateModel(const std::string& name, const Eigen::MatrixXd& A,
                         const Eigen::MatrixXd& B, const Eigen::MatrixXd& C, const Dataset& data,
                         bool offset, bool increments, const Eigen::MatrixXd& D) {
  Evaluation e;
  e.model_name = name;
  LinearSimulator sim(A, B, C, data.position, offset, D);
  const int p = data.p;
  auto init = [&](GroupFit* g) {
    if (g->output.empty()) {
      g->output.assign(p, ChannelStats());
      g->velocity.assign(p, ChannelStats());
    }
  };
  init(&e.set[0]);
  init(&e.set[1]);
  for (const Segment& s : data.segments) {
    Eigen::VectorXd x0;
    Eigen::MatrixXd yh = sim.SimulateFitted(s, &x0, increments);
    const int set = s.validation ? 1 : 0;
    GroupFit* groups[2] = {&e.set[set], &e.record[set][s.record]};
    init(groups[1]);
    for (GroupFit* g : groups) {
      g->samples += s.samples();
      for (int k = 0; k < s.samples(); ++k) {
        for (int a = 0; a < p; ++a) {
          g->output[a].Add(s.y(k, a), yh(k, a));
          if (!data.position) g->velocity[a].Add(s.y(k, a), yh(k, a));
        }
      }
      if (data.position) {
        for (int k = 0; k + 1 < s.samples(); ++k) {
          const double h = s.t[k + 1] - s.t[k];
          for (int a = 0; a < p; ++a) {
            g->velocity[a].Add((s.y(k + 1, a) - s.y(k, a)) / h, (yh(k + 1, a) - yh(k, a)) / h);
          }
        }
      }
    }
    e.y_hat.push_back(std::move(yh));
    e.x0.push_back(std::move(x0));
  }
  return e;
}

}  // namespace safeqp::ident
