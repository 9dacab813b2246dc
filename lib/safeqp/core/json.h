// Minimal JSON text output shared by every writer of JSON (CLI summaries,
// sweep journals).
#ifndef SAFEQP_CORE_JSON_H_
#define SAFEQP_CORE_JSON_H_

#include <string>

namespace safeqp {

/// A double as JSON: null for non-finite, integers without exponent, else the
/// shortest text that reads back to the same double.
std::string JsonNumber(double v);
/// Quotes and escapes a string for JSON.
std::string JsonString(const std::string& s);

}  // namespace safeqp

#endif  // SAFEQP_CORE_JSON_H_
