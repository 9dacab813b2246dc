// Small JSON formatting helpers of the identification module (the apps have
// their own; the library must not depend on them). Thread-safe.
#ifndef SAFEQP_IDENT_JSON_H_
#define SAFEQP_IDENT_JSON_H_

#include <string>
#include <vector>

#include <Eigen/Core>

namespace safeqp::ident {

/// Shortest round-trip form of v; "null" when not finite.
std::string JsonNum(double v);
/// Quoted, escaped string.
std::string JsonStr(const std::string& s);
/// [a, b, ...].
std::string JsonArray(const std::vector<double>& v);
/// Matrix as a list of rows.
std::string JsonMatrix(const Eigen::MatrixXd& m);

}  // namespace safeqp::ident

#endif  // SAFEQP_IDENT_JSON_H_
