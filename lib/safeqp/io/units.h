// Units of scenario fields and run metrics, as plots and tables label them.
//
// FieldUnit follows the unit column of scenarios/README.md: the path is a
// `--set` / sweep axis path ("agents[0].position[1]", "filters[1].c_P");
// sequence indices are ignored, so a vector and its components share a unit.
// MetricUnit follows RunSummary (core/simulator.h). Both return "" for a
// dimensionless quantity or a name they do not know; `*boolean` (optional)
// is set when the metric is a flag stored as 0/1.
#ifndef SAFEQP_IO_UNITS_H_
#define SAFEQP_IO_UNITS_H_

#include <string>

namespace safeqp {

/// Unit of the scenario field at `path` ("m", "m/s", "s", "1/s", ...); "" when
/// dimensionless or unknown.
std::string FieldUnit(const std::string& path);

/// Unit of the run metric `name` (a name of VisitMetrics); "" when
/// dimensionless or unknown. `boolean`, when given, says whether the metric is
/// a 0/1 flag.
std::string MetricUnit(const std::string& name, bool* boolean = nullptr);

}  // namespace safeqp

#endif  // SAFEQP_IO_UNITS_H_
