#include "safeqp/ident/json.h"

namespace safeqp::ident {

Json JsonMatrix(const Eigen::MatrixXd& m) {
  Json rows = Json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    Json& row = rows.emplace_back(Json::array());
    for (Eigen::Index c = 0; c < m.cols(); ++c) row.push_back(m(r, c));
  }
  return rows;
}

}  // namespace safeqp::ident
