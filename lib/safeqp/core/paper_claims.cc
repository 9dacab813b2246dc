#include "safeqp/core/paper_claims.h"

#include <cmath>
#include <sstream>
#include <tuple>
#include <utility>

namespace safeqp {

const char* ToString(ClaimVerdict v) {
  switch (v) {
    case ClaimVerdict::kHolds:
      return "holds";
    case ClaimVerdict::kFails:
      return "fails";
    case ClaimVerdict::kMissing:
      return "missing";
  }
  return "missing";
}

Claim MakeClaim(const std::string& what, const std::string& evidence, bool holds,
                std::vector<ClaimThreshold> thresholds) {
  return {what, evidence, holds ? ClaimVerdict::kHolds : ClaimVerdict::kFails,
          std::move(thresholds)};
}

Claim MissingClaim(const std::string& what, const std::string& why,
                   std::vector<ClaimThreshold> thresholds) {
  return {what, why, ClaimVerdict::kMissing, std::move(thresholds)};
}

std::string ClaimNumber(double v, int precision) {
  std::ostringstream os;
  os.precision(precision);
  os << v;
  return os.str();
}

bool AllHold(const std::vector<Claim>& claims) {
  for (const Claim& c : claims) {
    if (!c.holds()) return false;
  }
  return true;
}

namespace {

std::string Num(double v, int precision = 4) { return ClaimNumber(v, precision); }

/// Entry `k` of a per-agent vector; NaN when absent.
double At(const std::vector<double>& v, std::size_t k) {
  return k < v.size() ? v[k] : std::nan("");
}

}  // namespace

std::string PositionText(const std::vector<double>& p) {
  bool zero = true;
  for (const double x : p) zero = zero && x == 0.0;
  if (zero) return "0";
  std::string text = "[";
  for (std::size_t k = 0; k < p.size(); ++k) text += (k ? ", " : "") + Num(p[k]);
  return text + "]";
}

std::vector<Claim> Example1Claims(const Example1Figures& f) {
  const std::string what =
      "Example 1: conventional QP infeasible at " + f.agent + " = " + PositionText(f.position);
  std::vector<ClaimThreshold> t = {{"conflicting constraints", 2, "1"}};
  if (!f.ran) return {MissingClaim(what, "the QP was not evaluated", t)};
  return {MakeClaim(what, std::string("status ") + ToString(f.status),
                    f.status == FilterStatus::kInfeasible && f.conflicting_rows == 2, t)};
}

std::vector<Claim> MapClaims(const std::optional<MapGrowth>& rp,
                             const std::optional<MapGrowth>& rprf) {
  const double kJump = 5.0, kBounded = 1.5;
  const std::string jump =
      "Example 2: RP's map changes suddenly near p1 = 0 (Lipschitz figure far above RPRF's)";
  const std::string bounded =
      "Example 3: RPRF's map is Lipschitz (figure bounded under refinement)";
  std::vector<ClaimThreshold> tj = {{"ratio RP / RPRF on the finest grid", kJump, "1"}};
  std::vector<ClaimThreshold> tb = {{"ratio finest / coarsest", kBounded, "1"}};
  std::vector<Claim> out;
  const std::string no_rp = "no map of an RP filter", no_rprf = "no map of an RPRF filter";
  if (rp && rprf) {
    out.push_back(MakeClaim(jump,
                            "finest grid: RP " + Num(rp->fine) + " vs RPRF " + Num(rprf->fine) +
                                " 1/s (x" + Num(rp->fine / rprf->fine, 3) + ")",
                            rp->fine > kJump * rprf->fine, tj));
  } else {
    out.push_back(MissingClaim(jump, rp ? no_rprf : no_rp, tj));
  }
  if (rprf) {
    std::string evidence = "RPRF " + Num(rprf->coarse) + " -> " + Num(rprf->fine) + " 1/s for " +
                           Num(rprf->coarse_spacing / rprf->fine_spacing) + "x finer spacing";
    if (rp) evidence += "; RP " + Num(rp->coarse) + " -> " + Num(rp->fine);
    out.push_back(MakeClaim(bounded, evidence, rprf->fine < kBounded * rprf->coarse, tb));
  } else {
    out.push_back(MissingClaim(bounded, no_rprf, tb));
  }
  return out;
}

std::vector<Claim> Sec6bClaims(const SimulationFigures& f) {
  const double kPast = 1.0;
  std::vector<ClaimThreshold> td = {{"D", f.D, "m"}};
  std::vector<ClaimThreshold> tp = {{"distance past the gap centre along v^c", kPast, "m"}};
  const std::string collides = "Sec. VI-B: RP collides", safe = "Sec. VI-B: RPRF does not collide",
                    passes = "Sec. VI-B: RPRF passes between the obstacles";
  std::vector<Claim> out;
  if (f.rp) {
    out.push_back(MakeClaim(collides,
                            "min distance " + Num(f.rp->min_distance) + " < D = " + Num(f.D),
                            f.rp->collision, td));
  } else {
    out.push_back(MissingClaim(collides, "no run of an RP filter", td));
  }
  if (!f.rprf) {
    out.push_back(MissingClaim(safe, "no run of an RPRF filter", td));
    out.push_back(MissingClaim(passes, "no run of an RPRF filter", tp));
    return out;
  }
  out.push_back(MakeClaim(safe, "min distance " + Num(f.rprf->min_distance) + " >= " + Num(f.D),
                          !f.rprf->collision, td));
  // Past the gap: agent 1's final position beyond the gap centre along its command.
  const std::size_t n = f.command.size();
  double norm = 0, along = 0;
  for (std::size_t k = 0; k < n; ++k) norm += f.command[k] * f.command[k];
  norm = std::sqrt(norm);
  for (std::size_t k = 0; k < n; ++k) {
    along += (At(f.rprf->final_position, k) - At(f.gap_centre, k)) * f.command[k] / norm;
  }
  if (n == 0 || !(norm > 0) || f.rprf->final_position.size() < n) {
    out.push_back(MissingClaim(passes, "no command direction or final position", tp));
    return out;
  }
  std::string position = "[";
  for (std::size_t k = 0; k < n; ++k) {
    position += (k ? ", " : "") + Num(f.rprf->final_position[k], 3);
  }
  out.push_back(MakeClaim(
      passes, "final position " + position + "], " + Num(along, 3) + " m past the gap centre",
      along > kPast, tp));
  return out;
}

std::vector<Claim> Sec6cClaims(const SimulationFigures& f) {
  const double kSudden = 2.0;
  std::vector<ClaimThreshold> td = {{"D", f.D, "m"}};
  std::vector<ClaimThreshold> ts = {{"ratio RP / RPRF of agent 1's max dv*/dt", kSudden, "1"}};
  std::vector<Claim> out;
  for (const auto& [run, what, none] :
       {std::make_tuple(&f.rp, "Sec. VI-C: no collision with RP", "no run of an RP filter"),
        std::make_tuple(&f.rprf, "Sec. VI-C: no collision with RPRF",
                        "no run of an RPRF filter")}) {
    if (*run) {
      out.push_back(MakeClaim(what, "min distance " + Num((*run)->min_distance) + " >= " + Num(f.D),
                              !(*run)->collision, td));
    } else {
      out.push_back(MissingClaim(what, none, td));
    }
  }
  const std::string sudden = "Sec. VI-C: RP's v*_1 changes suddenly, RPRF's does not";
  if (!f.rp || !f.rprf || f.rp->agent_max_vstar_rate.empty() ||
      f.rprf->agent_max_vstar_rate.empty()) {
    out.push_back(MissingClaim(sudden,
                               !f.rp     ? "no run of an RP filter"
                               : !f.rprf ? "no run of an RPRF filter"
                                         : "no agent in the runs",
                               ts));
    return out;
  }
  const double a = f.rp->agent_max_vstar_rate[0], b = f.rprf->agent_max_vstar_rate[0];
  out.push_back(MakeClaim(sudden,
                          "agent 1 max dv*/dt: RP " + Num(a) +
                              " at t = " + Num(At(f.rp->vstar_rate_peak_time, 0)) + " s vs RPRF " +
                              Num(b) + " m/s^2 (x" + Num(a / b, 3) + ")",
                          a > kSudden * b, ts));
  return out;
}

std::vector<Claim> StartSweepClaims(const std::vector<SweepCount>& counts) {
  auto never = [](const std::string& from) {
    return "Sec. VI-B sweep: RPRF never collides from " + from + " start positions";
  };
  const std::string many = "Sec. VI-B sweep: RP collides from many start positions";
  const std::vector<ClaimThreshold> t0 = {{"collisions", 0, "1"}};
  std::vector<Claim> out;
  bool rp = false, rprf = false;
  for (const SweepCount& c : counts) {
    const std::string evidence =
        std::to_string(c.collisions) + " of " + std::to_string(c.runs) + " collide";
    if (c.type == FilterType::kRprf && !rprf) {
      rprf = true;
      out.push_back(MakeClaim(never(std::to_string(c.runs)), evidence, c.collisions == 0, t0));
    }
    if (c.type == FilterType::kRp && !rp) {
      rp = true;
      out.push_back(MakeClaim(many, evidence, c.collisions > 0, t0));
    }
  }
  const std::string why = counts.empty() ? "the sweep did not run" : "";
  if (!rprf) {
    out.push_back(
        MissingClaim(never("the"), counts.empty() ? why : "no RPRF filter in the sweep", t0));
  }
  if (!rp) {
    out.push_back(MissingClaim(many, counts.empty() ? why : "no RP filter in the sweep", t0));
  }
  return out;
}

}  // namespace safeqp
