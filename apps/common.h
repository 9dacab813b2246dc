// Shared pieces of the safeqp subcommands: exit codes, scenario loading with
// error reporting, naming of QP rows; JSON through safeqp/io/json.h.
#ifndef SAFEQP_APPS_COMMON_H_
#define SAFEQP_APPS_COMMON_H_

#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "safeqp/core/scenario.h"
#include "safeqp/io/json.h"

namespace safeqp::app {

/// Process exit codes of every subcommand.
constexpr int kExitOk = 0;
constexpr int kExitRunFailed = 1;
constexpr int kExitBadInput = 2;

/// Loads a scenario with `--set PATH=VALUE` overrides; prints errors (and
/// warnings) to stderr. Empty on error.
std::optional<Scenario> LoadOrReport(const std::string& path,
                                     const std::vector<std::string>& sets = {});

/// The files a loaded scenario was read from: `path` and every actuation
/// model file its agents name (what an output must never overwrite).
std::vector<std::string> ScenarioInputs(const std::string& path, const Scenario& s);

/// Prints OutputPathProblem(output, inputs) and returns false when `output`
/// cannot be written (io/output_guard.h).
bool CheckOutput(const std::string& output, const std::vector<std::string>& inputs,
                 const std::string& option = "-o");

/// Names of the neighbours of `agent` in QP row order (other agents, then obstacles).
std::vector<std::string> NeighborNames(const Scenario& s, int agent);

/// Human name of QP row `row` of `filter` for an agent with these neighbours.
std::string RowName(const SafetyFilter& filter, const std::vector<std::string>& neighbors, int row);

/// Folder of the data safeqp ships (scenarios/, tools/, identification/data/):
/// $SAFEQP_DATA_DIR when set; else, for an installed executable, its
/// bin/../share/safeqp (the relative path of the install layout); for the
/// executable of a build tree, the source tree it was built from.
std::string DataDir();

}  // namespace safeqp::app

#endif  // SAFEQP_APPS_COMMON_H_
