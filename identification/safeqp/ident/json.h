// JSON values of the identification module's reports, on the project's one
// JSON path (io/json.h). Build-tree header, not installed: the public headers
// give the reports as JSON text (VerifyJson, IdentifyJson, ReplayJson).
#ifndef SAFEQP_IDENT_JSON_H_
#define SAFEQP_IDENT_JSON_H_

#include <Eigen/Core>

#include "safeqp/io/json.h"

namespace safeqp::ident {

struct VerifyReport;

/// A matrix as a list of rows.
Json JsonMatrix(const Eigen::MatrixXd& m);
/// The object VerifyJson writes.
Json VerifyReportJson(const VerifyReport& r);

}  // namespace safeqp::ident

#endif  // SAFEQP_IDENT_JSON_H_
