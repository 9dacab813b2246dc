#include "safeqp/ident/paper_claims.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace safeqp::ident {

ValidationFit ValidationOf(const Evaluation& e) { return {e.set[1], e.record[1]}; }

double SmallestValidationMargin(const ValidationFit& identified, const ValidationFit& compared) {
  double margin = INFINITY;
  for (const auto& [record, fa] : identified.records) {
    auto fb = compared.records.find(record);
    if (fb == compared.records.end()) continue;
    for (std::size_t c = 0; c < fa.velocity.size() && c < fb->second.velocity.size(); ++c) {
      const double diff = fa.velocity[c].Fit() - fb->second.velocity[c].Fit();
      if (!std::isfinite(diff)) return std::nan("");  // An undefined fit: no verdict.
      margin = std::min(margin, diff);
    }
  }
  return std::isfinite(margin) ? margin : std::nan("");  // Nothing compared: no margin.
}

std::string FitText(const GroupFit& g) {
  std::string s;
  for (std::size_t c = 0; c < g.velocity.size(); ++c) {
    const double v = g.velocity[c].Fit();
    char buf[64] = "-";
    if (std::isfinite(v)) std::snprintf(buf, sizeof buf, "%.1f", v);
    s += (c ? " / " : "") + std::string(buf);
  }
  return s;
}

namespace {

std::string Num(double v, int precision) { return ClaimNumber(v, precision); }

/// Assumption 1's thresholds for a verification with tolerance `tol`.
std::vector<ClaimThreshold> AssumptionThresholds(double tol) {
  return {{"max Re(lambda) below", 0.0, "1/s"}, {"|I + C A^-1 B| at most", tol, "1"}};
}

}  // namespace

std::vector<Claim> IdentificationClaims(const std::vector<IdentifiedModelFigures>& models) {
  std::vector<Claim> out;
  // The paper's model: the compared model of the first identification that has one.
  const ModelFigures* paper = nullptr;
  for (const IdentifiedModelFigures& m : models) {
    if (m.model && m.compared) {
      paper = &*m.compared;
      break;
    }
  }
  const std::string paper_what =
      "Sec. VI-A: the paper's model satisfies Assumption 1 (Hurwitz, unit DC gain)";
  if (paper == nullptr) {
    out.push_back(MissingClaim(paper_what,
                               models.empty() ? "no identification ran"
                                              : "no identification compared with the paper's model",
                               AssumptionThresholds(VerifyOptions().dc_gain_tolerance)));
  } else {
    out.push_back(MakeClaim(paper_what,
                            "|I + C A^-1 B| = " + Num(paper->verify.dc_residual, 3) + ", margin " +
                                Num(paper->verify.stability_margin, 3) + " 1/s",
                            paper->verify.passes(),
                            AssumptionThresholds(paper->verify.dc_tolerance)));
  }
  const std::vector<ClaimThreshold> tm = {
      {"smallest validation fit margin above", 0.0, "% points"}};
  for (const IdentifiedModelFigures& m : models) {
    const std::string beats = "Sec. VI-A: the " + m.label +
                              " model beats the paper's on the validation phase, every agent and "
                              "axis";
    const std::string assumption = "Sec. VI-A: the " + m.label + " model satisfies Assumption 1";
    if (!m.model) {
      const std::string why = "the identification from " + m.config + " did not run" +
                              (m.why.empty() ? "" : ": " + m.why);
      out.push_back(MissingClaim(beats, why, tm));
      out.push_back(
          MissingClaim(assumption, why, AssumptionThresholds(VerifyOptions().dc_gain_tolerance)));
      continue;
    }
    if (m.compared) {
      const double margin = SmallestValidationMargin(m.model->validation, m.compared->validation);
      out.push_back(MakeClaim(beats,
                              "all agents x / y: " + FitText(m.model->validation.all) + " vs " +
                                  FitText(m.compared->validation.all) + " %; smallest margin " +
                                  Num(margin, 3) + " points",
                              std::isfinite(margin) && margin > 0.0, tm));
    } else {
      out.push_back(MissingClaim(beats, m.config + " compares with no model", tm));
    }
    const ModelFigures& f = *m.model;
    if (f.verified) {
      out.push_back(MakeClaim(assumption, "|I + C A^-1 B| = " + Num(f.verify.dc_residual, 3),
                              f.verify.passes(), AssumptionThresholds(f.verify.dc_tolerance)));
    } else {
      out.push_back(MissingClaim(
          assumption,
          "not verified (Assumption 1 needs as many outputs as inputs and no feedthrough)",
          AssumptionThresholds(VerifyOptions().dc_gain_tolerance)));
    }
  }
  return out;
}

}  // namespace safeqp::ident
