// Reads scenario YAML into core::Scenario. The schema is documented in
// scenarios/README.md. Every error names file, line, column (1-based, from
// yaml-cpp's Mark), the field path, what was wrong and what is allowed;
// unknown keys are errors. Nothing here throws to the caller.
#ifndef SAFEQP_IO_SCENARIO_LOADER_H_
#define SAFEQP_IO_SCENARIO_LOADER_H_

#include <string>
#include <vector>

#include "safeqp/core/scenario.h"

namespace safeqp {

/// One finding of the loader.
struct LoadMessage {
  std::string file;     ///< As given to the loader ("<string>" for text input).
  int line = 0;         ///< 1-based; 0 when unknown.
  int column = 0;       ///< 1-based; 0 when unknown.
  std::string path;     ///< Field path, e.g. "filters[1].basis.n_p"; "" for the document.
  std::string message;  ///< What was wrong and what is allowed.
  bool warning = false;
  /// "file:line:column: path: message" (line/column omitted when unknown;
  /// "warning: " inserted before path for warnings).
  std::string ToString() const;
};

/// Result of loading: a scenario when `errors` is empty.
struct LoadResult {
  Scenario scenario;
  std::vector<LoadMessage> errors;
  std::vector<LoadMessage> warnings;
  bool ok() const { return errors.empty(); }
};

/// Loads and validates a scenario file (syntax, schema, Scenario::Validate).
/// `sets` are overrides "PATH=VALUE" (VALUE in YAML syntax) applied to the
/// document before it is read, e.g. "agents[0].position=[-1.5,1.5]"; PATH
/// names keys joined by '.' and sequence entries as [k] ([size] appends).
/// Errors in overridden fields are reported against "--set PATH=VALUE".
/// Model files (actuation.model) are resolved relative to the file's directory.
LoadResult LoadScenarioFile(const std::string& path, const std::vector<std::string>& sets = {});

/// The same for the text of the file `path`, already read (a sweep's runs
/// load the base text its identity was computed from): the same scenario,
/// messages and model-file resolution as LoadScenarioFile(path, sets) on a
/// file holding `text`.
LoadResult LoadScenarioText(const std::string& text, const std::string& path,
                            const std::vector<std::string>& sets = {});

/// Same for text; `name` is used as the file name in messages and model files
/// are resolved relative to the working directory.
LoadResult LoadScenarioString(const std::string& text, const std::string& name = "<string>",
                              const std::vector<std::string>& sets = {});

}  // namespace safeqp

#endif  // SAFEQP_IO_SCENARIO_LOADER_H_
