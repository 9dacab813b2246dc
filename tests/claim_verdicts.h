// The verdicts of a list of claims, for the paper-claim tests
// (test_paper_claims.cc, test_ident_paper_claims.cc).
#ifndef SAFEQP_TESTS_CLAIM_VERDICTS_H_
#define SAFEQP_TESTS_CLAIM_VERDICTS_H_

#include <vector>

#include "safeqp/core/paper_claims.h"

namespace safeqp_test {

inline std::vector<safeqp::ClaimVerdict> Verdicts(const std::vector<safeqp::Claim>& claims) {
  std::vector<safeqp::ClaimVerdict> v;
  for (const safeqp::Claim& c : claims) v.push_back(c.verdict);
  return v;
}

inline constexpr safeqp::ClaimVerdict H = safeqp::ClaimVerdict::kHolds;
inline constexpr safeqp::ClaimVerdict F = safeqp::ClaimVerdict::kFails;
inline constexpr safeqp::ClaimVerdict M = safeqp::ClaimVerdict::kMissing;

}  // namespace safeqp_test

#endif  // SAFEQP_TESTS_CLAIM_VERDICTS_H_
