// The paper's claims (SPEC section 5) as typed values, and the verdict of
// each from the figures `safeqp reproduce` measures. Pure functions of plain
// figures: the same verdict for the same numbers, whoever computed them.
//
// A claim whose figures are missing (its run did not happen, or the scenario
// has no filter of the type the claim is about) is a failed claim with
// verdict kMissing, never a skipped one. Thresholds are named and kept with
// the claim; parameters the evidence quotes (D, the command's direction)
// come from the scenarios, filter roles from FilterType.
#ifndef SAFEQP_CORE_PAPER_CLAIMS_H_
#define SAFEQP_CORE_PAPER_CLAIMS_H_

#include <optional>
#include <string>
#include <vector>

#include "safeqp/core/safety_filter.h"
#include "safeqp/core/simulator.h"

namespace safeqp {

/// A number a verdict compares with, by name ("ratio", "D").
struct ClaimThreshold {
  std::string name;
  double value = 0;
  std::string units;  ///< "1" when dimensionless.
};

enum class ClaimVerdict {
  kHolds,    ///< The figures show it.
  kFails,    ///< The figures contradict it.
  kMissing,  ///< A figure it needs is missing: counts as failed.
};

/// "holds", "fails", "missing".
const char* ToString(ClaimVerdict v);

struct Claim {
  std::string what;      ///< The statement.
  std::string evidence;  ///< The figures behind the verdict (or what is missing).
  ClaimVerdict verdict = ClaimVerdict::kMissing;
  std::vector<ClaimThreshold> thresholds;
  bool holds() const { return verdict == ClaimVerdict::kHolds; }
};

/// A claim from a comparison: kHolds when `holds`, else kFails.
Claim MakeClaim(const std::string& what, const std::string& evidence, bool holds,
                std::vector<ClaimThreshold> thresholds = {});
/// A claim whose figures are missing (`why`: what is missing).
Claim MissingClaim(const std::string& what, const std::string& why,
                   std::vector<ClaimThreshold> thresholds = {});

/// The number text of evidence and summaries: `precision` significant digits,
/// iostream's default format ("0.6", "1.23e+03", "inf", "nan").
std::string ClaimNumber(double v, int precision = 4);

/// True when every claim holds.
bool AllHold(const std::vector<Claim>& claims);

// ---- Example 1: the conventional QP at the agent's position.
struct Example1Figures {
  std::string agent;             ///< The agent's name ("p1").
  std::vector<double> position;  ///< Its position, where the QP is evaluated.
  bool ran = false;
  FilterStatus status = FilterStatus::kOk;
  int conflicting_rows = 0;  ///< Rows of the conflict the solver reports.
};
/// "0" when every coordinate is zero, else "[x, y]" (ClaimNumber, 4 digits).
std::string PositionText(const std::vector<double>& p);
/// "conventional QP infeasible at p1 = 0" (the agent's name and position):
/// status infeasible with 2 conflicting rows.
std::vector<Claim> Example1Claims(const Example1Figures& f);

// ---- Examples 2 and 3: the Lipschitz figure of a map, coarsest and finest grid.
struct MapGrowth {
  std::string label;  ///< "example2 rp".
  FilterType type = FilterType::kRp;
  double coarse = 0, fine = 0;                  ///< max |dv*|/|dp|, 1/s.
  double coarse_spacing = 0, fine_spacing = 0;  ///< Grid spacings of the two, m.
};
/// RP's growth (`rp`, Example 2) and RPRF's (`rprf`, Example 3): RP's finest
/// figure above 5 x RPRF's; RPRF's finest below 1.5 x its coarsest.
std::vector<Claim> MapClaims(const std::optional<MapGrowth>& rp,
                             const std::optional<MapGrowth>& rprf);

// ---- Sec. VI-B and VI-C: simulations with RP and RPRF.
struct SimulationFigures {
  double D = 0;                        ///< The scenario's safety.D, m.
  std::vector<double> gap_centre;      ///< Mean of the obstacles' positions (Sec. VI-B).
  std::vector<double> command;         ///< Agent 1's constant command v^c (Sec. VI-B).
  std::optional<RunSummary> rp, rprf;  ///< The runs of the RP and RPRF filters.
};
/// Sec. VI-B: RP collides, RPRF does not, RPRF ends more than 1 m past the
/// gap centre along v^c.
std::vector<Claim> Sec6bClaims(const SimulationFigures& f);
/// Sec. VI-C: neither collides; RP's max dv*/dt of agent 1 above 2 x RPRF's.
std::vector<Claim> Sec6cClaims(const SimulationFigures& f);

// ---- Sec. VI-B from a grid of start positions (a sweep).
struct SweepCount {
  std::string filter;
  FilterType type = FilterType::kRp;
  long runs = 0, collisions = 0;
  double worst = 0;  ///< Smallest min distance, m.
};
/// `counts` empty: the sweep did not run. RPRF never collides, RP collides
/// from some start positions.
std::vector<Claim> StartSweepClaims(const std::vector<SweepCount>& counts);

}  // namespace safeqp

#endif  // SAFEQP_CORE_PAPER_CLAIMS_H_
