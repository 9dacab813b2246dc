// Validation problems: what a Validate pass returns instead of throwing.
#ifndef SAFEQP_CORE_PROBLEM_H_
#define SAFEQP_CORE_PROBLEM_H_

#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

namespace safeqp {

/// One finding of a validation pass.
struct Problem {
  /// Field path relative to the validated object, e.g. "delta" or "basis.n_p".
  std::string path;
  /// What is wrong and what is allowed.
  std::string message;
  /// Warnings do not stop a run; errors do.
  bool warning = false;
};

using Problems = std::vector<Problem>;

/// The one number text of messages and reports: `v` as "%.*g" with
/// `significant` digits (clamped to 1..17), and one text for the non-finite
/// values: "nan" (whatever its sign bit), "inf", "-inf". (JSON numbers are
/// NumberText's, io/json.h: shortest round trip, null when not finite.)
inline std::string FormatNumber(double v, int significant) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  const int digits = significant < 1 ? 1 : significant > 17 ? 17 : significant;
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

/// A number as validation messages print it: 6 significant digits (the
/// stream's default format).
inline std::string ProblemNumber(double v) { return FormatNumber(v, 6); }

/// A CPU time estimate as limit messages print it, two significant digits in
/// the largest fitting unit: "about 45 CPU-seconds", "about 3.2 CPU-hours",
/// "about 1.2e+03 CPU-days" (the unit in the text, so an estimate reads as such).
inline std::string ApproxCpuTime(double seconds) {
  static const struct {
    double seconds;
    const char* name;
  } kUnits[] = {{86400.0, "CPU-days"}, {3600.0, "CPU-hours"}, {60.0, "CPU-minutes"}};
  double v = seconds;
  const char* unit = "CPU-seconds";
  for (const auto& u : kUnits) {
    if (seconds >= u.seconds) {
      v = seconds / u.seconds;
      unit = u.name;
      break;
    }
  }
  return "about " + FormatNumber(v, 2) + " " + unit;
}

/// True when `problems` holds at least one error (not only warnings).
inline bool HasErrors(const Problems& problems) {
  for (const Problem& p : problems) {
    if (!p.warning) return true;
  }
  return false;
}

/// Prefixes every path in `problems` with `prefix` (joined by '.').
inline void PrefixPaths(const std::string& prefix, Problems* problems) {
  for (Problem& p : *problems) {
    p.path = p.path.empty() ? prefix : prefix + "." + p.path;
  }
}

}  // namespace safeqp

#endif  // SAFEQP_CORE_PROBLEM_H_
