// The work behind `map`, `run` and `reproduce`, shared so that every
// subcommand writes the same files and reports the same figures.
#ifndef SAFEQP_APPS_ACTIONS_H_
#define SAFEQP_APPS_ACTIONS_H_

#include <atomic>
#include <string>
#include <vector>

#include "safeqp/core/filter_map.h"
#include "safeqp/core/scenario.h"
#include "safeqp/core/simulator.h"
#include "safeqp/io/json.h"
#include "safeqp/io/map_writer.h"

namespace safeqp::app {

/// Selects filters by name (all when `names` is empty); false with a message
/// naming the valid choices when a name is unknown.
bool SelectFilters(const Scenario& s, const std::vector<std::string>& names,
                   std::vector<const FilterParams*>* out, std::string* error);

/// Simulates the scenario once per filter into the trace layout of
/// io/trace_writer.h at `path`, recording what s.output selects, every
/// ResolveRecordEvery-th step. The file is kept (renamed) even when a run
/// ends early; false only when the file itself failed.
/// `threads` runs each simulation's phases in parallel (same results).
bool RunScenario(const Scenario& s, const std::vector<const FilterParams*>& filters,
                 const std::string& path, const std::atomic<bool>* cancel,
                 std::vector<RunSummary>* out, std::string* error, int threads = 1);

/// Adds every metric of a run to the JSON object `out` (VisitMetrics order).
void AddMetricsJson(const RunSummary& r, Json* out);
/// JSON object for a map summary.
Json MapJson(const MapSummary& m);

}  // namespace safeqp::app

#endif  // SAFEQP_APPS_ACTIONS_H_
