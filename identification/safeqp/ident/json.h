// JSON helpers of the identification module: arrays and matrices on top of
// the project's number and string formatting (core/json.h). Thread-safe.
#ifndef SAFEQP_IDENT_JSON_H_
#define SAFEQP_IDENT_JSON_H_

#include <Eigen/Core>
#include <string>
#include <vector>

#include "safeqp/core/json.h"

namespace safeqp::ident {

/// [a, b, ...] with safeqp::JsonNumber elements.
std::string JsonArray(const std::vector<double>& v);
/// Matrix as a list of rows.
std::string JsonMatrix(const Eigen::MatrixXd& m);

}  // namespace safeqp::ident

#endif  // SAFEQP_IDENT_JSON_H_
