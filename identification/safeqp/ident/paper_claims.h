// The claims of Sec. VI-A (the actuation model identified from the paper's
// flight log) as typed values (core/paper_claims.h), from the figures of the
// identification: the validation fits of each identified model and of the
// model it is compared with, and their Assumption 1 checks.
//
// As in core/paper_claims.h, a claim whose figures are missing (the
// identification did not run, no model to compare with, a model that was not
// verified) is a failed claim with verdict kMissing, never a skipped one; an
// undefined fit (NaN: a constant signal) gives no margin and the claim fails.
#ifndef SAFEQP_IDENT_PAPER_CLAIMS_H_
#define SAFEQP_IDENT_PAPER_CLAIMS_H_

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "safeqp/core/paper_claims.h"
#include "safeqp/ident/evaluate.h"
#include "safeqp/ident/verify.h"

namespace safeqp::ident {

/// A model's fit on the validation set: all records together and per record.
struct ValidationFit {
  GroupFit all;                     ///< Evaluation::set[1].
  std::map<int, GroupFit> records;  ///< Evaluation::record[1].
};
/// The validation part of `e`.
ValidationFit ValidationOf(const Evaluation& e);

/// What the claims need of one model (identified or compared).
struct ModelFigures {
  std::string name;
  ValidationFit validation;
  bool verified = false;  ///< `verify` is filled.
  VerifyReport verify;
};

/// One identification of Sec. VI-A.
struct IdentifiedModelFigures {
  std::string label;                     ///< "identified, coupled".
  std::string config;                    ///< The config file it is identified from.
  std::optional<ModelFigures> model;     ///< Empty: the identification did not run (`why`).
  std::string why;                       ///< Why it did not run.
  std::optional<ModelFigures> compared;  ///< The first model of its config's `compare`.
};

/// The smallest (identified - compared) velocity fit, in fit % points, over
/// the records both have and their common axes; NaN when any of these fits is
/// undefined or there is none to compare.
double SmallestValidationMargin(const ValidationFit& identified, const ValidationFit& compared);

/// "x / y": the step-mean velocity fit % of each axis, one decimal ("-" when undefined).
std::string FitText(const GroupFit& g);

/// Sec. VI-A. The paper's model (the compared model of the first
/// identification that has one) satisfies Assumption 1; for each
/// identification, the identified model beats the compared one on the
/// validation phase for every record and axis (smallest margin > 0 fit %
/// points) and satisfies Assumption 1.
std::vector<Claim> IdentificationClaims(const std::vector<IdentifiedModelFigures>& models);

}  // namespace safeqp::ident

#endif  // SAFEQP_IDENT_PAPER_CLAIMS_H_
