// The verdicts of Sec. VI-A's claims (ident/paper_claims.h) on hand-made
// figures. A channel's fit % is set through its sums: with sum = 0, sumsq = 2
// over n = 2 samples (|y - mean| = sqrt 2), sse = 2 (1 - f/100)^2 gives the
// fit f = 100 (1 - |y - yhat| / |y - mean|) exactly as ChannelStats defines
// it; sumsq = 0 makes the signal constant and the fit undefined (NaN).
#include <catch2/catch.hpp>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "claim_verdicts.h"
#include "safeqp/ident/paper_claims.h"

using namespace safeqp;
using namespace safeqp::ident;

namespace {

ChannelStats Channel(double fit) {
  ChannelStats c;
  c.n = 2;
  c.sum = 0;
  if (std::isnan(fit)) return c;  // sumsq = 0: constant signal.
  c.sumsq = 2;
  c.sse = 2 * (1 - fit / 100) * (1 - fit / 100);
  return c;
}

GroupFit Group(std::vector<double> fits) {
  GroupFit g;
  for (const double f : fits) g.velocity.push_back(Channel(f));
  g.output = g.velocity;
  return g;
}

/// A model with validation fits per record (x / y) and the overall fit.
ModelFigures Model(const std::string& name, std::vector<std::vector<double>> records,
                   bool passes = true) {
  ModelFigures m;
  m.name = name;
  m.validation.all = Group(records.at(0));
  for (std::size_t r = 0; r < records.size(); ++r) {
    m.validation.records[static_cast<int>(r)] = Group(records[r]);
  }
  m.verified = true;
  m.verify.hurwitz = true;
  m.verify.stability_margin = -2.5;
  m.verify.dc_tolerance = 5e-3;
  m.verify.dc_residual = passes ? 1e-4 : 0.2;
  m.verify.dc_ok = passes;
  return m;
}

IdentifiedModelFigures Identified(const std::string& label, std::optional<ModelFigures> model,
                                  std::optional<ModelFigures> compared) {
  IdentifiedModelFigures f;
  f.label = label;
  f.config = label + ".yaml";
  f.model = std::move(model);
  f.compared = std::move(compared);
  return f;
}

using safeqp_test::F;
using safeqp_test::H;
using safeqp_test::M;
using safeqp_test::Verdicts;

const std::vector<std::vector<double>> kPaper = {{60, 65}, {70, 85}, {50, 40}};

}  // namespace

TEST_CASE("Validation margin: the smallest difference over common records and axes", "[ident]") {
  const ModelFigures paper = Model("paper", kPaper);
  // Differences 20, 5 / 5, 5 / 30, 7.5: the smallest is 5.
  const ModelFigures a = Model("a", {{80, 70}, {75, 90}, {80, 47.5}});
  CHECK(SmallestValidationMargin(a.validation, paper.validation) == Approx(5).margin(1e-9));
  // One axis of one record 0.5 points worse: negative.
  const ModelFigures b = Model("b", {{80, 70}, {75, 84.5}, {80, 47.5}});
  CHECK(SmallestValidationMargin(b.validation, paper.validation) == Approx(-0.5).margin(1e-9));
  // An undefined fit on either side: NaN, whatever the others.
  const ModelFigures c = Model("c", {{80, 70}, {NAN, 90}, {80, 47.5}});
  CHECK(std::isnan(SmallestValidationMargin(c.validation, paper.validation)));
  CHECK(std::isnan(SmallestValidationMargin(paper.validation, c.validation)));
  // Only records both have count; none in common: NaN.
  ModelFigures d = Model("d", {{99, 99}});
  d.validation.records.clear();
  d.validation.records[7] = Group({99, 99});
  CHECK(std::isnan(SmallestValidationMargin(d.validation, paper.validation)));
  d.validation.records[1] = Group({71, 86});
  CHECK(SmallestValidationMargin(d.validation, paper.validation) == Approx(1).margin(1e-9));
  CHECK(FitText(Group({80, NAN})) == "80.0 / -");
}

TEST_CASE("Sec. VI-A claims: pass, fail and undefined fits", "[ident]") {
  const ModelFigures paper = Model("paper", kPaper);
  const std::vector<Claim> c = IdentificationClaims(
      {Identified("coupled", Model("a", {{80, 70}, {75, 90}, {80, 47.5}}), paper),
       Identified("per axis", Model("b", {{80, 70}, {75, 84.5}, {80, 47.5}}, false), paper)});
  // The paper's Assumption 1, then per model: beats the paper's, Assumption 1.
  REQUIRE(c.size() == 5);
  CHECK(Verdicts(c) == std::vector<ClaimVerdict>{H, H, H, F, F});
  CHECK(c[0].what == "Sec. VI-A: the paper's model satisfies Assumption 1 (Hurwitz, unit DC gain)");
  CHECK(c[1].what ==
        "Sec. VI-A: the coupled model beats the paper's on the validation phase, every agent and "
        "axis");
  CHECK(c[1].evidence ==
        "all agents x / y: 80.0 / 70.0 vs 60.0 / 65.0 %; smallest margin 5 points");
  CHECK(c[3].evidence ==
        "all agents x / y: 80.0 / 70.0 vs 60.0 / 65.0 %; smallest margin -0.5 points");
  CHECK(c[4].what == "Sec. VI-A: the per axis model satisfies Assumption 1");
  CHECK(c[4].evidence == "|I + C A^-1 B| = 0.2");
  CHECK(c[1].thresholds.at(0).value == 0.0);
  REQUIRE(c[2].thresholds.size() == 2);
  CHECK(c[2].thresholds[1].value == 5e-3);  // The tolerance the model was verified with.
  CHECK(c[2].thresholds[0].units == "1/s");

  // A margin of exactly zero does not beat; an undefined fit gives no verdict but a failure.
  const std::vector<Claim> z = IdentificationClaims(
      {Identified("tie", Model("t", kPaper), paper),
       Identified("nan", Model("n", {{80, 70}, {75, NAN}, {80, 47.5}}), paper)});
  CHECK(Verdicts(z) == std::vector<ClaimVerdict>{H, F, H, F, H});
  CHECK(z[3].evidence.find("smallest margin nan") != std::string::npos);

  // An unstable paper model fails its claim.
  ModelFigures unstable = paper;
  unstable.verify.hurwitz = false;
  unstable.verify.stability_margin = 0.3;
  const std::vector<Claim> u =
      IdentificationClaims({Identified("coupled", Model("a", {{80, 70}}), unstable)});
  CHECK(Verdicts(u) == std::vector<ClaimVerdict>{F, H, H});
  CHECK(u[0].evidence == "|I + C A^-1 B| = 0.0001, margin 0.3 1/s");
}

TEST_CASE("Sec. VI-A claims: a missing model or comparison is a failed claim", "[ident]") {
  const ModelFigures paper = Model("paper", kPaper);
  // The first identification did not run: its claims are missing, the paper's
  // model comes from the second one's comparison.
  IdentifiedModelFigures failed = Identified("coupled", std::nullopt, std::nullopt);
  failed.why = "bad input";
  std::vector<Claim> c = IdentificationClaims(
      {failed, Identified("per axis", Model("b", {{80, 70}, {75, 90}, {80, 47.5}}), paper)});
  CHECK(Verdicts(c) == std::vector<ClaimVerdict>{H, M, M, H, H});
  CHECK(c[1].evidence == "the identification from coupled.yaml did not run: bad input");
  CHECK_FALSE(AllHold(c));

  // No comparison anywhere: the paper's claim and the margin claim are missing.
  c = IdentificationClaims({Identified("coupled", Model("a", {{80, 70}}), std::nullopt)});
  CHECK(Verdicts(c) == std::vector<ClaimVerdict>{M, M, H});

  // Not verified (outputs and inputs differ): Assumption 1 is missing, not failed or held.
  ModelFigures unverified = Model("a", {{80, 70}, {75, 90}, {80, 47.5}});
  unverified.verified = false;
  c = IdentificationClaims({Identified("coupled", unverified, paper)});
  CHECK(Verdicts(c) == std::vector<ClaimVerdict>{H, H, M});

  // Nothing ran at all.
  c = IdentificationClaims({});
  CHECK(Verdicts(c) == std::vector<ClaimVerdict>{M});
  CHECK_FALSE(AllHold(c));
}
