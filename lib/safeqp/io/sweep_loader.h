// Reads sweep files (schema in scenarios/README.md, "Sweeps"). Errors name
// file, line, column and the field path, as for scenarios; nothing throws.
#ifndef SAFEQP_IO_SWEEP_LOADER_H_
#define SAFEQP_IO_SWEEP_LOADER_H_

#include <string>
#include <vector>

#include "safeqp/core/sweep.h"
#include "safeqp/io/scenario_loader.h"

namespace safeqp {

struct SweepLoadResult {
  SweepSpec spec;
  std::vector<LoadMessage> errors;
  bool ok() const { return errors.empty(); }
};

/// Loads a sweep file and its base scenario. Besides the sweep's own schema,
/// it loads the base scenario with the overrides of the first point, so an
/// unknown field path (or a value the schema refuses) is reported here, at the
/// axis that names it, before any run starts. `base_sets` ("PATH=VALUE", as
/// `--set`) override the base scenario for every point (SweepSpec::base_sets);
/// one on a path an axis sets is an error.
SweepLoadResult LoadSweepFile(const std::string& path,
                              const std::vector<std::string>& base_sets = {});

}  // namespace safeqp

#endif  // SAFEQP_IO_SWEEP_LOADER_H_
