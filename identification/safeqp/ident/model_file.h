// Linear actuation model files: the format scenarios load with
// `actuation: {type: linear, model: FILE}` (scenarios/models/crazyflie.yaml):
//
//   name: crazyflie                 # optional
//   description: ...                # optional
//   A: [[...], ...]                 # nz x nz, rows as sequences
//   B: [[...], ...]                 # nz x n
//   C: [[...], ...]                 # n x nz
//
// Reading reports every problem with file:line:column; shapes are checked
// (ValidateLinear's shape rules, n = rows of C) but stability is not, so a
// caller can report an unstable model instead of refusing it. Thread-safe.
#ifndef SAFEQP_IDENT_MODEL_FILE_H_
#define SAFEQP_IDENT_MODEL_FILE_H_

#include <Eigen/Core>
#include <string>
#include <vector>

#include "safeqp/io/scenario_loader.h"

namespace safeqp::ident {

/// Contents of a model file.
struct LinearModelFile {
  std::string name;
  std::string description;
  Eigen::MatrixXd A, B, C;
  /// Optional direct feedthrough (outputs x inputs), written only when
  /// non-empty: an identified model with D (or with more or fewer outputs than
  /// inputs) is not an actuation model for scenarios, which have none.
  Eigen::MatrixXd D;
};

/// Reads `path`; on failure returns false and fills `errors`.
bool ReadModelFile(const std::string& path, LinearModelFile* out, std::vector<LoadMessage>* errors);

/// Writes `model` with a leading comment block (`comment`, one or more lines,
/// written as "# ..."). Numbers use 17 significant digits (exact round trip).
/// Written to a temporary name and renamed; false with `error` on failure.
bool WriteModelFile(const std::string& path, const LinearModelFile& model,
                    const std::string& comment, std::string* error);

}  // namespace safeqp::ident

#endif  // SAFEQP_IDENT_MODEL_FILE_H_
