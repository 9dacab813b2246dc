#include "safeqp/io/json.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <stdexcept>

namespace safeqp {

std::string NumberText(double v) {
  if (!std::isfinite(v)) return "null";
  if (v == std::floor(v) && std::fabs(v) < 1e15) return std::to_string(static_cast<long long>(v));
  // The shortest precision that reads back to the same double (17 always does).
  char buf[32];
  for (int prec = 1; prec <= 17; ++prec) {
    std::snprintf(buf, sizeof buf, "%.*g", prec, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

namespace {

void Dump(const Json& j, JsonLayout layout, int depth, std::string* out) {
  const bool spaced = layout != JsonLayout::kCompact;
  const char* comma = spaced ? ", " : ",";
  // kLines: the top-level object one member a line, its arrays of objects one element a line.
  const bool lines = layout == JsonLayout::kLines &&
                     ((depth == 0 && j.is_object()) ||
                      (depth == 1 && j.is_array() && !j.empty() && j.front().is_object()));
  const std::string inner = lines ? ",\n" + std::string(2 * depth + 2, ' ') : comma;
  const std::string open = lines ? "\n" + std::string(2 * depth + 2, ' ') : "";
  const std::string close = lines ? "\n" + std::string(2 * depth, ' ') : "";
  switch (j.type()) {
    case Json::value_t::object: {
      if (j.empty()) {
        *out += "{}";
        return;
      }
      *out += "{" + open;
      bool first = true;
      for (auto it = j.begin(); it != j.end(); ++it) {
        if (!first) *out += inner;
        first = false;
        *out += Json(it.key()).dump(-1, ' ', false, Json::error_handler_t::replace);
        *out += spaced ? ": " : ":";
        Dump(it.value(), layout, depth + 1, out);
      }
      *out += close + "}";
      return;
    }
    case Json::value_t::array: {
      if (j.empty()) {
        *out += "[]";
        return;
      }
      *out += "[" + open;
      bool first = true;
      for (const Json& e : j) {
        if (!first) *out += inner;
        first = false;
        Dump(e, layout, depth + 1, out);
      }
      *out += close + "]";
      return;
    }
    case Json::value_t::number_float:
      *out += NumberText(j.get<double>());
      return;
    default:  // Strings, integers, booleans, null.
      *out += j.dump(-1, ' ', false, Json::error_handler_t::replace);
  }
}

}  // namespace

std::string DumpJson(const Json& j, JsonLayout layout) {
  std::string out;
  Dump(j, layout, 0, &out);
  return out;
}

std::optional<Json> ParseJson(const std::string& text, std::string* error) {
  try {
    return Json::parse(text);
  } catch (const Json::parse_error& e) {
    if (error != nullptr) {
      // e.byte: the 1-based offset of the byte where parsing stopped.
      const std::size_t at = std::min<std::size_t>(e.byte > 0 ? e.byte - 1 : 0, text.size());
      std::size_t line = 1, column = 1;
      for (std::size_t k = 0; k < at; ++k) {
        if (text[k] == '\n') {
          ++line;
          column = 1;
        } else {
          ++column;
        }
      }
      // nlohmann's message after its "[json.exception.parse_error.N] parse error at ...: ".
      std::string what = e.what();
      const std::size_t colon = what.find(": ");
      if (colon != std::string::npos) what = what.substr(colon + 2);
      *error = "line " + std::to_string(line) + ", column " + std::to_string(column) + ": " + what;
    }
    return std::nullopt;
  } catch (const Json::exception& e) {
    if (error != nullptr) *error = e.what();
    return std::nullopt;
  }
}

double JsonDouble(const Json& j) {
  if (j.is_null()) return std::numeric_limits<double>::quiet_NaN();
  if (!j.is_number()) {
    throw std::invalid_argument(std::string("a number or null, not ") + j.type_name());
  }
  return j.get<double>();
}

}  // namespace safeqp
