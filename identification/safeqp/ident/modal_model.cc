#include "safeqp/ident/modal_model.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace safeqp::ident {

int ModalStructure::nz() const {
  int n = 0;
  for (int b : blocks) n += b;
  return n;
}

int ModalStructure::gauge() const {
  int g = 0;
  for (int b : blocks) g += b;  // a scaled rotation per pair (2), a scaling per real mode (1)
  return g + (unit_dc ? p * m : 0);
}

StepPlan MakeStepPlan(const Eigen::VectorXd& t) {
  StepPlan plan;
  const int T = static_cast<int>(t.size());
  // Group steps equal to within 1e-9 s: sort the distinct rounded values.
  std::vector<std::pair<long long, double>> keyed;
  for (int k = 0; k + 1 < T; ++k) {
    const double h = t[k + 1] - t[k];
    keyed.push_back({std::llround(h * 1e9), h});
  }
  std::vector<long long> keys;
  for (const auto& kv : keyed) keys.push_back(kv.first);
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  plan.steps.assign(keys.size(), 0.0);
  std::vector<int> count(keys.size(), 0);
  for (const auto& kv : keyed) {
    const int id = static_cast<int>(std::lower_bound(keys.begin(), keys.end(), kv.first) - keys.begin());
    plan.step_id.push_back(id);
    plan.steps[id] += kv.second;  // mean of the group
    ++count[id];
  }
  for (size_t i = 0; i < keys.size(); ++i) plan.steps[i] /= count[i];
  return plan;
}

void ModalToMatrices(const ModalStructure& s, const double* theta, Eigen::MatrixXd* A, Eigen::MatrixXd* B,
                     Eigen::MatrixXd* C) {
  const int nz = s.nz(), m = s.m, p = s.p;
  std::vector<std::array<double, 4>> Ab;
  modal_internal::Blocks(s, theta, &Ab);
  A->setZero(nz, nz);
  int row = 0;
  for (size_t j = 0; j < s.blocks.size(); ++j) {
    const int n = s.blocks[j];
    for (int r = 0; r < n; ++r) {
      for (int c = 0; c < n; ++c) (*A)(row + r, row + c) = Ab[j][r * n + c];
    }
    row += n;
  }
  const double* Bp = theta + s.num_mode_params();
  B->resize(nz, m);
  for (int i = 0; i < nz; ++i) {
    for (int j = 0; j < m; ++j) (*B)(i, j) = Bp[i * m + j];
  }
  std::vector<double> Cv(p * nz);
  EffectiveC(s, theta, Cv.data());
  C->resize(p, nz);
  for (int i = 0; i < p; ++i) {
    for (int j = 0; j < nz; ++j) (*C)(i, j) = Cv[i * nz + j];
  }
}

void PairParameters(double re1, double re2, double im, double sigma_min, double* a, double* b) {
  // Pair -s +/- sqrt(-q): complex (im > 0) q = im^2, s = -re1; real q = -((re1 - re2) / 2)^2,
  // s = -(re1 + re2) / 2. With e = s - sigma_min: a = ln e, b = ln(q + e^2).
  const double s = im > 0 ? -re1 : -0.5 * (re1 + re2);
  const double q = im > 0 ? im * im : -0.25 * (re1 - re2) * (re1 - re2);
  const double e = std::max(s - sigma_min, 1e-9);
  *a = std::log(e);
  *b = std::log(std::max(q + e * e, 1e-12 * e * e));
}

}  // namespace safeqp::ident
