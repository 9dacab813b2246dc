#include "safeqp/io/claims_json.h"

#include "safeqp/io/json.h"

namespace safeqp {

std::string ClaimsJson(const std::vector<SectionClaims>& sections) {
  Json claims = Json::array();
  bool all = true;
  for (const SectionClaims& s : sections) {
    for (const Claim& c : s.claims) {
      Json thresholds = Json::array();
      for (const ClaimThreshold& t : c.thresholds) {
        thresholds.push_back({{"name", t.name}, {"value", t.value}, {"unit", t.units}});
      }
      claims.push_back({{"section", s.section},
                        {"what", c.what},
                        {"evidence", c.evidence},
                        {"verdict", c.holds() ? "pass" : "fail"},
                        {"missing", c.verdict == ClaimVerdict::kMissing},
                        {"thresholds", std::move(thresholds)}});
      all = all && c.holds();
    }
  }
  return DumpJson({{"all_hold", all}, {"claims", std::move(claims)}}, JsonLayout::kLines);
}

}  // namespace safeqp
