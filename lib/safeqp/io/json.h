// The one JSON path of safeqp: every JSON text the project writes (run, qp, map,
// compare, verify, identify and replay --json, sweep journals, bench results
// and the bench worker protocol) is built as a Json value and written by
// DumpJson; every JSON text it reads (journals, bench results and worker
// answers) goes through ParseJson. Values are nlohmann-json's, with objects
// keeping their members in insertion order.
//
// Numbers are written as NumberText writes them, which is also the number text
// of the CSV table: integral values as integers ("3", never "3.0"), the rest
// as the shortest text that reads back to the same double, non-finite values
// as null (read back as NaN by JsonDouble).
//
// Built-tree header: not installed, so that nlohmann-json stays out of the
// installed package's interface.
#ifndef SAFEQP_IO_JSON_H_
#define SAFEQP_IO_JSON_H_

#include <nlohmann/json.hpp>
#include <optional>
#include <string>

namespace safeqp {

/// A JSON value whose objects keep their insertion order.
using Json = nlohmann::ordered_json;

/// Text of a double: "null" when not finite; an integral value below 1e15 in
/// magnitude as an integer ("3", "-0" as "0"); else the shortest "%.*g" text
/// that reads back to the same double ("0.1", "1e-05", "1.5e+20").
std::string NumberText(double v);

/// How DumpJson lays a value out.
enum class JsonLayout {
  kCompact,  ///< One line, no spaces: {"a":1,"b":[2,3]}
  kSpaced,   ///< One line, ", " and ": " separators: {"a": 1, "b": [2, 3]}
  /// kSpaced, except that a top-level object has one member per line (indent
  /// 2) and a member of it that is an array of objects one element per line
  /// (indent 4). A JSON text for people to read and diff (bench results).
  kLines,
};

/// The JSON text of `j` (no trailing newline). Numbers as NumberText; strings
/// escaped by nlohmann-json, UTF-8 kept as it is and invalid UTF-8 bytes
/// replaced by U+FFFD.
std::string DumpJson(const Json& j, JsonLayout layout = JsonLayout::kCompact);

/// Parses one JSON text. Nullopt with *error ("line L, column C: what") when
/// the text is not JSON; never throws.
std::optional<Json> ParseJson(const std::string& text, std::string* error = nullptr);

/// A parsed number as a double, NaN for null (how NumberText writes NaN);
/// throws std::invalid_argument for a value of another type.
double JsonDouble(const Json& j);

}  // namespace safeqp

#endif  // SAFEQP_IO_JSON_H_
