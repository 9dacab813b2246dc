// Names of enumerators as files and outputs spell them: one table per enum,
// read by both the printer (ToString) and the readers (the scenario loader,
// the sweep journal), so that a name is written once (Ceres' types.cc
// pattern: XToString and StringToX from one table).
#ifndef SAFEQP_CORE_ENUM_NAMES_H_
#define SAFEQP_CORE_ENUM_NAMES_H_

#include <initializer_list>
#include <string>
#include <vector>

namespace safeqp {

/// One enumerator and its name.
template <typename T>
struct EnumName {
  const char* name;
  T value;
};

/// A name table: every enumerator once, in declaration order.
template <typename T>
using EnumNames = std::vector<EnumName<T>>;

/// The name of `value` in `table`; "unknown" when it is not there.
template <typename T>
const char* EnumToString(const EnumNames<T>& table, T value) {
  for (const EnumName<T>& e : table) {
    if (e.value == value) return e.name;
  }
  return "unknown";
}

/// The enumerator named `name` in `table`; false (and *out unchanged) when none is.
template <typename T>
bool StringToEnum(const EnumNames<T>& table, const std::string& name, T* out) {
  for (const EnumName<T>& e : table) {
    if (name == e.name) {
      *out = e.value;
      return true;
    }
  }
  return false;
}

/// A table of `values` named by `to_string` (for enums whose names live in a
/// ToString switch).
template <typename T>
EnumNames<T> NamesFrom(std::initializer_list<T> values, const char* (*to_string)(T)) {
  EnumNames<T> out;
  for (T v : values) out.push_back({to_string(v), v});
  return out;
}

}  // namespace safeqp

#endif  // SAFEQP_CORE_ENUM_NAMES_H_
