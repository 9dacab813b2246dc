// The verdicts of the paper's claims (core/paper_claims.h) on hand-made
// figures: each claim holds on figures that show it, fails on figures that
// contradict it (just beyond its threshold), and is a failed "missing" claim
// when its run is absent; evidence quotes the scenario's D, not a constant.
#include <catch2/catch.hpp>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "claim_verdicts.h"
#include "safeqp/core/paper_claims.h"
#include "safeqp/io/claims_json.h"
#include "safeqp/io/json.h"

using namespace safeqp;

namespace {

RunSummary Run(double min_distance, bool collision, double vstar_rate = 1.0,
               std::vector<double> final_position = {0.0, 0.0}) {
  RunSummary r;
  r.min_distance = min_distance;
  r.collision = collision;
  r.agent_max_vstar_rate = {vstar_rate};
  r.vstar_rate_peak_time = {1.5};
  r.final_position = std::move(final_position);
  return r;
}

using safeqp_test::F;
using safeqp_test::H;
using safeqp_test::M;
using safeqp_test::Verdicts;

}  // namespace

TEST_CASE("Claim helpers: holds only when the comparison holds, and missing counts as failed",
          "[claims]") {
  CHECK(MakeClaim("a", "e", true).holds());
  CHECK(MakeClaim("a", "e", false).verdict == F);
  const Claim m = MissingClaim("a", "no run", {{"D", 0.6, "m"}});
  CHECK(m.verdict == M);
  CHECK_FALSE(m.holds());
  CHECK(m.thresholds.at(0).name == "D");
  CHECK(AllHold({MakeClaim("a", "", true), MakeClaim("b", "", true)}));
  CHECK_FALSE(AllHold({MakeClaim("a", "", true), m}));
  CHECK(std::string(ToString(M)) == "missing");
  CHECK(ClaimNumber(0.6) == "0.6");
  CHECK(ClaimNumber(71.1111, 4) == "71.11");
  CHECK(ClaimNumber(10.0 / 3.0, 3) == "3.33");
}

TEST_CASE("Example 1: infeasible with two conflicting rows", "[claims]") {
  Example1Figures f;
  f.ran = true;
  f.status = FilterStatus::kInfeasible;
  f.conflicting_rows = 2;
  CHECK(Verdicts(Example1Claims(f)) == std::vector<ClaimVerdict>{H});
  CHECK(Example1Claims(f)[0].evidence == "status infeasible");
  f.conflicting_rows = 1;
  CHECK(Verdicts(Example1Claims(f)) == std::vector<ClaimVerdict>{F});
  f.conflicting_rows = 2;
  f.status = FilterStatus::kOk;
  CHECK(Verdicts(Example1Claims(f)) == std::vector<ClaimVerdict>{F});
  f.ran = false;
  CHECK(Verdicts(Example1Claims(f)) == std::vector<ClaimVerdict>{M});
  // The statement names the scenario's agent and position.
  f.agent = "p1";
  f.position = {0.0, -0.0};
  CHECK(Example1Claims(f)[0].what == "Example 1: conventional QP infeasible at p1 = 0");
  f.agent = "q";
  f.position = {0.5, -1.25};
  CHECK(Example1Claims(f)[0].what == "Example 1: conventional QP infeasible at q = [0.5, -1.25]");
}

TEST_CASE("Examples 2 and 3: RP's finest figure above 5 x RPRF's, RPRF's growth below 1.5",
          "[claims]") {
  const MapGrowth rp{"example2 rp", FilterType::kRp, 25, 71, 0.04, 0.01};
  MapGrowth rprf{"example3 rprf", FilterType::kRprf, 6.8, 7.1, 0.04, 0.01};
  std::vector<Claim> c = MapClaims(rp, rprf);
  CHECK(Verdicts(c) == std::vector<ClaimVerdict>{H, H});
  CHECK(c[1].evidence == "RPRF 6.8 -> 7.1 1/s for 4x finer spacing; RP 25 -> 71");
  rprf.fine = 71.0 / 5.0 + 0.01;  // Just above a fifth of RP's: no longer "far above".
  CHECK(Verdicts(MapClaims(rp, rprf)) == std::vector<ClaimVerdict>{F, F});
  rprf = {"example3 rprf", FilterType::kRprf, 6.8, 1.5 * 6.8 + 0.01, 0.04, 0.01};
  CHECK(Verdicts(MapClaims(rp, rprf)) == std::vector<ClaimVerdict>{H, F});
  CHECK(Verdicts(MapClaims(std::nullopt, rprf)) == std::vector<ClaimVerdict>{M, F});
  CHECK(Verdicts(MapClaims(rp, std::nullopt)) == std::vector<ClaimVerdict>{M, M});
}

TEST_CASE("Sec. VI-B: RP collides, RPRF does not and ends past the gap along v^c", "[claims]") {
  SimulationFigures f;
  f.D = 0.75;  // Not the paper's 0.6: the evidence quotes the scenario's.
  f.gap_centre = {1.0, 1.0};
  f.command = {3.0, -3.0};
  f.rp = Run(0.5, true);
  // 1.2 m along (1, -1)/sqrt(2) from the gap centre.
  const double a = 1.2 / std::sqrt(2.0);
  f.rprf = Run(0.8, false, 1.0, {1.0 + a, 1.0 - a});
  std::vector<Claim> c = Sec6bClaims(f);
  CHECK(Verdicts(c) == std::vector<ClaimVerdict>{H, H, H});
  CHECK(c[0].evidence == "min distance 0.5 < D = 0.75");
  CHECK(c[1].evidence == "min distance 0.8 >= 0.75");
  CHECK(c[2].evidence.find("1.2 m past the gap centre") != std::string::npos);
  // 0.9 m past: not beyond the 1 m the claim asks.
  const double b = 0.9 / std::sqrt(2.0);
  f.rprf = Run(0.8, false, 1.0, {1.0 + b, 1.0 - b});
  CHECK(Verdicts(Sec6bClaims(f)) == std::vector<ClaimVerdict>{H, H, F});
  f.rp = Run(0.8, false);
  f.rprf = Run(0.5, true, 1.0, {1.0 + a, 1.0 - a});
  CHECK(Verdicts(Sec6bClaims(f)) == std::vector<ClaimVerdict>{F, F, H});
  f.rp.reset();
  CHECK(Verdicts(Sec6bClaims(f)) == std::vector<ClaimVerdict>{M, F, H});
  f.rprf.reset();
  CHECK(Verdicts(Sec6bClaims(f)) == std::vector<ClaimVerdict>{M, M, M});
}

TEST_CASE("Sec. VI-C: neither collides, and RP's max dv*/dt above 2 x RPRF's", "[claims]") {
  SimulationFigures f;
  f.D = 0.25;
  f.rp = Run(0.31, false, 9.0);
  f.rprf = Run(0.28, false, 3.0);
  std::vector<Claim> c = Sec6cClaims(f);
  CHECK(Verdicts(c) == std::vector<ClaimVerdict>{H, H, H});
  CHECK(c[0].evidence == "min distance 0.31 >= 0.25");
  CHECK(c[2].evidence == "agent 1 max dv*/dt: RP 9 at t = 1.5 s vs RPRF 3 m/s^2 (x3)");
  f.rprf = Run(0.28, false, 4.6);  // 9 / 4.6 < 2.
  CHECK(Verdicts(Sec6cClaims(f)) == std::vector<ClaimVerdict>{H, H, F});
  f.rp = Run(0.2, true, 9.0);
  CHECK(Verdicts(Sec6cClaims(f)) == std::vector<ClaimVerdict>{F, H, F});
  f.rprf.reset();
  CHECK(Verdicts(Sec6cClaims(f)) == std::vector<ClaimVerdict>{F, M, M});
}

TEST_CASE("Start-position sweep: RPRF never collides, RP does, and no sweep: both missing",
          "[claims]") {
  std::vector<SweepCount> counts = {{"rp", FilterType::kRp, 25, 16, 0.4},
                                    {"mine", FilterType::kRprf, 25, 0, 0.61}};
  std::vector<Claim> c = StartSweepClaims(counts);
  CHECK(Verdicts(c) == std::vector<ClaimVerdict>{H, H});
  CHECK(c[0].what == "Sec. VI-B sweep: RP collides from many start positions");
  CHECK(c[1].what == "Sec. VI-B sweep: RPRF never collides from 25 start positions");
  CHECK(c[1].evidence == "0 of 25 collide");
  counts[1].collisions = 1;
  counts[0].collisions = 0;
  CHECK(Verdicts(StartSweepClaims(counts)) == std::vector<ClaimVerdict>{F, F});
  // The filter's role comes from its type, not its name.
  counts = {{"rprf", FilterType::kRp, 25, 3, 0.4}};
  c = StartSweepClaims(counts);
  CHECK(Verdicts(c) == std::vector<ClaimVerdict>{H, M});
  CHECK(Verdicts(StartSweepClaims({})) == std::vector<ClaimVerdict>{M, M});
}

TEST_CASE("claims.json: every claim with its section, verdict and named thresholds", "[claims]") {
  const std::vector<SectionClaims> sections = {
      {"Example 1",
       {MakeClaim("a \"quoted\" claim", "status infeasible", true,
                  {{"conflicting constraints", 2, "1"}})}},
      {"Sec. VI-B",
       {MakeClaim("b", "min distance 0.4 < D = 0.6", false, {{"D", 0.6, "m"}}),
        MissingClaim("c", "no run of an RPRF filter", {{"undefined", std::nan(""), "m"}})}},
      {"empty", {}}};
  std::string error;
  const std::optional<Json> j = ParseJson(ClaimsJson(sections), &error);
  REQUIRE(j.has_value());
  CHECK(error.empty());
  CHECK((*j)["all_hold"] == false);
  const Json& c = (*j)["claims"];
  REQUIRE(c.size() == 3);
  const char* section[] = {"Example 1", "Sec. VI-B", "Sec. VI-B"};
  const char* what[] = {"a \"quoted\" claim", "b", "c"};
  const char* verdict[] = {"pass", "fail", "fail"};
  const bool missing[] = {false, false, true};
  for (int k = 0; k < 3; ++k) {
    INFO("claim " << k);
    CHECK(c[k]["section"] == section[k]);
    CHECK(c[k]["what"] == what[k]);
    CHECK(c[k]["verdict"] == verdict[k]);
    CHECK(c[k]["missing"] == missing[k]);
    REQUIRE(c[k]["thresholds"].size() == 1);
  }
  CHECK(c[0]["evidence"] == "status infeasible");
  CHECK(c[0]["thresholds"][0]["name"] == "conflicting constraints");
  CHECK(JsonDouble(c[0]["thresholds"][0]["value"]) == 2.0);
  CHECK(c[0]["thresholds"][0]["unit"] == "1");
  CHECK(JsonDouble(c[1]["thresholds"][0]["value"]) == 0.6);
  CHECK(c[1]["thresholds"][0]["unit"] == "m");
  CHECK(c[2]["thresholds"][0]["value"].is_null());  // NaN is written as null.
  // Every claim holding: all_hold is true; no claims at all hold vacuously.
  const std::optional<Json> ok = ParseJson(ClaimsJson({{"x", {MakeClaim("a", "", true)}}}));
  REQUIRE(ok.has_value());
  CHECK((*ok)["all_hold"] == true);
  const std::optional<Json> none = ParseJson(ClaimsJson({}));
  REQUIRE(none.has_value());
  CHECK((*none)["claims"].empty());
}
