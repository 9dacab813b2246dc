#include "safeqp/ident/json.h"

namespace safeqp::ident {

std::string JsonArray(const std::vector<double>& v) {
  std::string s = "[";
  for (size_t i = 0; i < v.size(); ++i) s += (i ? "," : "") + JsonNumber(v[i]);
  return s + "]";
}

std::string JsonMatrix(const Eigen::MatrixXd& m) {
  std::string s = "[";
  for (int r = 0; r < m.rows(); ++r) {
    s += r ? ",[" : "[";
    for (int c = 0; c < m.cols(); ++c) s += (c ? "," : "") + JsonNumber(m(r, c));
    s += "]";
  }
  return s + "]";
}

}  // namespace safeqp::ident
