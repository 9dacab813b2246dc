// How one run ended: the status of a RunSummary (core/simulator.h) and of a
// sweep's record (io/results_table.h), with the names outputs and journals use.
#ifndef SAFEQP_CORE_RUN_STATUS_H_
#define SAFEQP_CORE_RUN_STATUS_H_

#include "safeqp/core/enum_names.h"

namespace safeqp {

/// Outcome of a run. Only kCompleted is a finished run; the others carry a
/// message (RunSummary::message) saying what happened.
enum class RunStatus {
  kCompleted,    ///< Simulated to the end.
  kNonFinite,    ///< A position or actuation state became NaN or infinite.
  kInterrupted,  ///< Stopped by SIGINT/SIGTERM; not finished (a sweep reruns it).
  kSinkError,    ///< The trace sink failed (e.g. disk full).
  kBadInput,     ///< A sweep run whose scenario did not load or validate.
};

/// "completed", "non_finite", "interrupted", "sink_error", "bad_input".
inline const EnumNames<RunStatus>& RunStatusNames() {
  static const EnumNames<RunStatus> names = {{"completed", RunStatus::kCompleted},
                                             {"non_finite", RunStatus::kNonFinite},
                                             {"interrupted", RunStatus::kInterrupted},
                                             {"sink_error", RunStatus::kSinkError},
                                             {"bad_input", RunStatus::kBadInput}};
  return names;
}

inline const char* ToString(RunStatus s) { return EnumToString(RunStatusNames(), s); }

}  // namespace safeqp

#endif  // SAFEQP_CORE_RUN_STATUS_H_
