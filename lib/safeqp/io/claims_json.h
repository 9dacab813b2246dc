// The claims `safeqp reproduce` checks (core/paper_claims.h), as the JSON
// text of DIR/claims.json:
//
//   {"all_hold": true,
//    "claims": [{"section": "Example 1", "what": "...", "evidence": "...",
//                "verdict": "pass", "missing": false,
//                "thresholds": [{"name": "...", "value": 2, "unit": "1"}]}, ...]}
//
// verdict is "pass" when the claim holds, else "fail"; missing is true when
// it failed because a figure it needs is missing (ClaimVerdict::kMissing).
// A threshold value that is not finite is written as null (io/json.h).
#ifndef SAFEQP_IO_CLAIMS_JSON_H_
#define SAFEQP_IO_CLAIMS_JSON_H_

#include <string>
#include <vector>

#include "safeqp/core/paper_claims.h"

namespace safeqp {

/// The claims of one section of the paper ("Sec. VI-B").
struct SectionClaims {
  std::string section;
  std::vector<Claim> claims;
};

/// The JSON text above (one object, no trailing newline).
std::string ClaimsJson(const std::vector<SectionClaims>& sections);

}  // namespace safeqp

#endif  // SAFEQP_IO_CLAIMS_JSON_H_
