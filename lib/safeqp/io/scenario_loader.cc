#include "safeqp/io/scenario_loader.h"

#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <sstream>
#include <utility>

#include "safeqp/io/yaml_guard.h"

namespace safeqp {

std::string LoadMessage::ToString() const {
  std::string s = file;
  if (line > 0) {
    s += ":" + std::to_string(line);
    if (column > 0) s += ":" + std::to_string(column);
  }
  s += ": ";
  if (warning) s += "warning: ";
  if (!path.empty()) s += path + ": ";
  return s + message;
}

namespace {

/// Larger inputs are refused before parsing (a scenario is a few kB): the
/// limit of every input reader (io/yaml_guard.h).
constexpr std::size_t kMaxFileBytes = kMaxInputTextBytes;
/// Errors beyond this many are summarised in one last message.
constexpr std::size_t kMaxErrors = 100;
/// Bounds that keep CheckPositiveBasis fast (O(n_p^2) in 2-D, O(n_p^3) in 3-D).
constexpr int kMaxPolygonSides = 1001;
constexpr int kMaxExplicitRows = 400;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// A 1-based source location; {0, 0} when unknown.
struct Loc {
  int line = 0;
  int column = 0;
};

Loc ToLoc(const YAML::Mark& m) {
  if (m.is_null() || m.line < 0 || m.column < 0) return {};
  return {m.line + 1, m.column + 1};
}

std::string Join(const std::string& parent, const std::string& key) {
  return parent.empty() ? key : parent + "." + key;
}

std::string Index(const std::string& parent, std::size_t i) {
  return parent + "[" + std::to_string(i) + "]";
}

/// True when `prefix` is a proper path prefix of `path` ("a.b" of "a.b.c" or "a.b[0]").
bool IsPathPrefix(const std::string& prefix, const std::string& path) {
  return !prefix.empty() && path.size() > prefix.size() &&
         path.compare(0, prefix.size(), prefix) == 0 &&
         (path[prefix.size()] == '.' || path[prefix.size()] == '[');
}

std::string ListNames(const std::vector<std::string>& names) {
  std::string s;
  for (std::size_t i = 0; i < names.size(); ++i) s += (i ? ", " : "") + names[i];
  return s;
}

/// Edit distance counting insertions, deletions, substitutions and adjacent
/// transpositions as 1 (optimal string alignment), ignoring ASCII case.
std::size_t EditDistance(const std::string& a, const std::string& b) {
  auto same = [&](std::size_t i, std::size_t j) {
    auto lower = [](char c) {
      return (c >= 'A' && c <= 'Z') ? static_cast<char>(c - 'A' + 'a') : c;
    };
    return lower(a[i]) == lower(b[j]);
  };
  std::vector<std::vector<std::size_t>> d(a.size() + 1, std::vector<std::size_t>(b.size() + 1));
  for (std::size_t i = 0; i <= a.size(); ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= b.size(); ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    for (std::size_t j = 1; j <= b.size(); ++j) {
      d[i][j] = std::min(
          {d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + (same(i - 1, j - 1) ? 0 : 1)});
      if (i > 1 && j > 1 && same(i - 1, j - 2) && same(i - 2, j - 1)) {
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
      }
    }
  }
  return d[a.size()][b.size()];
}

/// " (did you mean 'x'?)" for an allowed key a typo away from `key`, else "".
std::string Suggestion(const std::string& key, const std::vector<std::string>& allowed) {
  if (key.empty() || key.size() > 64) return "";
  // One edit for short keys, two for longer ones, never all of the key.
  std::size_t best = std::min<std::size_t>(key.size() <= 3 ? 1 : 2, key.size() - 1) + 1;
  std::string match;
  for (const std::string& a : allowed) {
    const std::size_t d = EditDistance(key, a);
    if (d < best) best = d, match = a;
  }
  return match.empty() ? "" : " (did you mean '" + match + "'?)";
}

std::string Shorten(const std::string& s) {
  constexpr std::size_t kMax = 40;
  return s.size() <= kMax ? s : s.substr(0, kMax) + "...";
}

enum class NumberKind { kNotNumber, kFinite, kNonFinite, kOutOfRange };

/// Parses a YAML 1.2 core-schema float or decimal integer:
///   [-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)([eE][-+]?[0-9]+)?,  [-+]?\.(inf|Inf|INF),  \.(nan|NaN|NAN).
/// Locale-independent.
NumberKind ParseNumber(const std::string& s, double* out) {
  std::size_t i = 0;
  const bool has_sign = !s.empty() && (s[0] == '+' || s[0] == '-');
  if (has_sign) ++i;
  const std::string body = s.substr(i);
  if (body == ".inf" || body == ".Inf" || body == ".INF") {
    *out = (s[0] == '-' ? -1.0 : 1.0) * std::numeric_limits<double>::infinity();
    return NumberKind::kNonFinite;
  }
  if (!has_sign && (body == ".nan" || body == ".NaN" || body == ".NAN")) {
    *out = kNaN;
    return NumberKind::kNonFinite;
  }
  auto is_digit = [&](std::size_t k) { return k < s.size() && s[k] >= '0' && s[k] <= '9'; };
  int digits = 0;
  while (is_digit(i)) ++i, ++digits;
  if (i < s.size() && s[i] == '.') {
    ++i;
    while (is_digit(i)) ++i, ++digits;
  }
  if (digits == 0) return NumberKind::kNotNumber;
  if (i < s.size() && (s[i] == 'e' || s[i] == 'E')) {
    ++i;
    if (i < s.size() && (s[i] == '+' || s[i] == '-')) ++i;
    int exponent_digits = 0;
    while (is_digit(i)) ++i, ++exponent_digits;
    if (exponent_digits == 0) return NumberKind::kNotNumber;
  }
  if (i != s.size()) return NumberKind::kNotNumber;
  // from_chars takes no leading '+'.
  const char* first = s.data() + (s[0] == '+' ? 1 : 0);
  const char* last = s.data() + s.size();
  const auto [ptr, ec] = std::from_chars(first, last, *out);
  if (ec == std::errc::result_out_of_range) return NumberKind::kOutOfRange;
  if (ec != std::errc() || ptr != last) return NumberKind::kNotNumber;
  return NumberKind::kFinite;
}

/// [-+]?[0-9]+
bool IsIntegerLiteral(const std::string& s) {
  std::size_t i = (!s.empty() && (s[0] == '+' || s[0] == '-')) ? 1 : 0;
  if (i == s.size()) return false;
  for (; i < s.size(); ++i) {
    if (s[i] < '0' || s[i] > '9') return false;
  }
  return true;
}

/// True for scalars YAML would resolve as numbers: plain, or tagged !!float / !!int.
bool MayBeNumber(const YAML::Node& n) {
  const std::string& tag = n.Tag();
  return tag == "?" || tag == "tag:yaml.org,2002:float" || tag == "tag:yaml.org,2002:int";
}

/// What a node is, for "expected X, got Y" messages.
std::string Describe(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Undefined:
      return "nothing";
    case YAML::NodeType::Null:
      return "an empty value";
    case YAML::NodeType::Sequence:
      return "a sequence";
    case YAML::NodeType::Map:
      return "a mapping";
    case YAML::NodeType::Scalar:
      break;
  }
  double unused;
  if (n.Tag() == "!") return "a quoted string \"" + Shorten(n.Scalar()) + "\"";
  if (MayBeNumber(n) && ParseNumber(n.Scalar(), &unused) != NumberKind::kNotNumber) {
    return "a number (" + Shorten(n.Scalar()) + ")";
  }
  return "a string '" + Shorten(n.Scalar()) + "'";
}

/// Finds the first byte that cannot be YAML text: NUL, a C0 control other than
/// tab/LF/CR, or a byte sequence that is not UTF-8. Returns its offset or npos.
std::size_t FindNonText(const std::string& text) {
  const auto* s = reinterpret_cast<const unsigned char*>(text.data());
  const std::size_t n = text.size();
  std::size_t i = 0;
  while (i < n) {
    const unsigned char c = s[i];
    if (c < 0x80) {
      if (c < 0x20 && c != '\t' && c != '\n' && c != '\r') return i;
      if (c == 0x7f) return i;
      ++i;
      continue;
    }
    int extra = 0;
    unsigned int code = 0;
    if (c >= 0xc2 && c <= 0xdf) {
      extra = 1, code = c & 0x1f;
    } else if (c >= 0xe0 && c <= 0xef) {
      extra = 2, code = c & 0x0f;
    } else if (c >= 0xf0 && c <= 0xf4) {
      extra = 3, code = c & 0x07;
    } else {
      return i;
    }
    if (i + extra >= n) return i;
    for (int k = 1; k <= extra; ++k) {
      if ((s[i + k] & 0xc0) != 0x80) return i;
      code = (code << 6) | (s[i + k] & 0x3f);
    }
    // Overlong forms, UTF-16 surrogates, beyond U+10FFFF.
    if ((extra == 2 && code < 0x800) || (extra == 3 && code < 0x10000) ||
        (code >= 0xd800 && code <= 0xdfff) || code > 0x10ffff) {
      return i;
    }
    i += extra + 1;
  }
  return std::string::npos;
}

Loc LocOfOffset(const std::string& text, std::size_t offset) {
  Loc loc{1, 1};
  for (std::size_t i = 0; i < offset; ++i) {
    if (text[i] == '\n') {
      ++loc.line;
      loc.column = 1;
    } else {
      ++loc.column;
    }
  }
  return loc;
}

/// The message for a byte found by FindNonText.
std::string NotText(char byte) {
  char hex[8];
  std::snprintf(hex, sizeof(hex), "0x%02x", static_cast<unsigned char>(byte));
  return std::string("not a YAML text file: byte ") + hex +
         " is neither printable text nor UTF-8 (binary data?)";
}

std::string TooLarge() {
  return "larger than " + std::to_string(kMaxFileBytes >> 20) + " MiB; not a scenario file";
}

/// Records where each YAML document of a stream starts, without building it.
///
/// yaml-cpp 0.7's LoadAll loops for ever, allocating, on a token that no node
/// consumes (a stray ',' at block level, jbeder/yaml-cpp#1040): every
/// HandleNextDocument then returns the same empty document again. Such a
/// document starts where the previous one did, which is how `stuck` detects it.
using DocumentScanner = YamlDocumentScanner;  // io/yaml_guard.h

/// A node of the document with its field path and location.
struct Value {
  YAML::Node node;
  std::string path;
  Loc loc;      ///< Of the value; of its key when the value is empty.
  Loc key_loc;  ///< Of its key (== loc for sequence items and the root).
};

template <typename T>
using Choice = EnumName<T>;

/// One pass over a document: schema checks while filling a Scenario, then
/// Scenario::Validate with each problem mapped back to a location.
class Loader {
 public:
  /// `base_dir`: directory against which model file paths are resolved.
  Loader(std::string file, std::string base_dir, std::vector<std::string> sets = {})
      : file_(std::move(file)), base_dir_(std::move(base_dir)), sets_(std::move(sets)) {}

  void Run(const std::string& text, LoadResult* result);

 private:
  using Fields = std::map<std::string, Value>;

  void Error(const Loc& loc, const std::string& path, const std::string& message) {
    errors_.push_back(At(loc, path, message, false));
  }
  /// A message at `loc` of the file, or against the command line for a field
  /// that came from --set.
  LoadMessage At(const Loc& loc, const std::string& path, const std::string& message,
                 bool warning) const {
    for (const auto& o : overridden_) {
      if (path == o.first || IsPathPrefix(o.first, path)) {
        return {"--set " + o.second, 0, 0, path, message, warning};
      }
    }
    return {file_, loc.line, loc.column, path, message, warning};
  }
  void Record(const Value& v) { locs_.emplace(v.path, v.loc); }

  // Structure.
  bool ReadMapping(const Value& v, const std::vector<std::string>& allowed, Fields* out);
  const Value* Required(const Fields& fields, const Value& parent, const std::string& key);
  static const Value* Find(const Fields& fields, const std::string& key);
  bool ReadSequence(const Value& v, const std::string& expected, std::vector<Value>* items);
  /// Reports a key that does not apply here: "only for <allowed_for> (<actual>)".
  void NotFor(const Value& key, const std::string& allowed_for, const std::string& actual);
  /// The value of `key` when given and `allowed`; when given but not allowed,
  /// reports NotFor and returns null.
  const Value* Applicable(const Fields& fields, const char* key, bool allowed,
                          const char* allowed_for, const std::string& actual);

  // Scalars and vectors. On failure they report, and numbers become NaN.
  bool ReadNumber(const Value& v, double* out);
  bool ReadInt(const Value& v, int* out);
  bool ReadString(const Value& v, std::string* out);
  bool ReadName(const Value& v, std::string* out);
  bool ReadVector(const Value& v, Eigen::VectorXd* out);
  void RequiredNumber(const Fields& fields, const Value& parent, const std::string& key,
                      double* out);
  void OptionalNumber(const Fields& fields, const std::string& key, double* out);
  template <typename T>
  bool ReadEnum(const Value& v, const std::string& what, const std::vector<Choice<T>>& choices,
                T* out);

  // The schema (scenarios/README.md).
  void ReadScenario(const Value& root, Scenario* s);
  void ReadSafety(const Value& v, BarrierParams* b);
  void ReadMu(const Value& v, BarrierParams* b);
  void ReadAlpha(const Value& v, BarrierParams* b);
  void ReadObstacle(const Value& v, std::size_t index, ObstacleSpec* o);
  void ReadAgent(const Value& v, std::size_t index, AgentSpec* a);
  void ReadCommand(const Value& v, CommandSpec* c);
  void ReadFilter(const Value& v, FilterParams* f);
  void ReadBasis(const Value& v, FilterParams* f);
  void ReadBraking(const Value& v, BrakingPolicy* b);
  bool ReadRows(const Value& v, Eigen::MatrixXd* out);
  void ReadMap(const Value& v, MapConfig* m);
  void ReadGridAxis(const Value& v, double* min, double* max, int* n);
  void ReadReference(const Value& v, CommandSpec* c);
  void ReadActuation(const Value& v, ActuationSpec* a);
  void ReadUncertainty(const Value& v, ActuationSpec* a);
  /// Reads A, B, C from a model file named by `v` (relative to base_dir_).
  void ReadModelFile(const Value& v, ActuationSpec* a);
  void ReadSimulation(const Value& v, SimulationConfig* c);
  /// `output:`; agent names resolve against `agents` (already read).
  void ReadOutput(const Value& v, const std::vector<AgentSpec>& agents, OutputConfig* o);
  bool ReadBool(const Value& v, bool* out);
  /// Applies the --set overrides to the document; false when one is invalid.
  bool ApplyOverrides(YAML::Node root);

  // Semantic checks.
  void AddValidation(const Scenario& s);
  Loc LocOfPath(std::string path) const;
  bool Suppressed(const std::string& path) const;
  void Finish(LoadResult* result);

  std::string file_;
  std::string base_dir_;
  std::vector<std::string> sets_;
  /// Field paths replaced by --set, with the spec that replaced them.
  std::vector<std::pair<std::string, std::string>> overridden_;
  int dimension_ = 2;
  std::vector<LoadMessage> errors_;
  std::vector<LoadMessage> warnings_;
  std::map<std::string, Loc> locs_;
  /// Subtrees whose Validate problems are consequences of an earlier error.
  std::vector<std::string> suppressed_;
  /// A model file as read: A, B, C and the errors inside it.
  struct ModelFile {
    bool readable = false;
    std::string why;  ///< Why it could not be read.
    Eigen::MatrixXd A, B, C;
    std::vector<LoadMessage> errors;
  };
  /// Model files by resolved path: a crowd sharing one is read and parsed once.
  std::map<std::string, ModelFile> model_files_;
};

bool Loader::ReadMapping(const Value& v, const std::vector<std::string>& allowed, Fields* out) {
  if (!v.node.IsMap()) {
    Error(v.loc, v.path,
          "expected a mapping with keys " + ListNames(allowed) + ", got " + Describe(v.node));
    return false;
  }
  for (auto it = v.node.begin(); it != v.node.end(); ++it) {
    const YAML::Node key = it->first;
    const YAML::Node value = it->second;
    const Loc key_loc = ToLoc(key.Mark());
    if (!key.IsScalar()) {
      Error(key_loc, v.path, "keys must be names, got " + Describe(key) + " as a key");
      continue;
    }
    const std::string& name = key.Scalar();
    const std::string path = Join(v.path, name);
    if (std::find(allowed.begin(), allowed.end(), name) == allowed.end()) {
      Error(key_loc, path,
            "unknown key '" + Shorten(name) + "'" + Suggestion(name, allowed) +
                "; allowed keys: " + ListNames(allowed));
      continue;
    }
    const auto previous = out->find(name);
    if (previous != out->end()) {
      Error(key_loc, path,
            "duplicate key '" + name + "' (first given at line " +
                std::to_string(previous->second.key_loc.line) + ")");
      continue;
    }
    Value child{value, path, ToLoc(value.Mark()), key_loc};
    // yaml-cpp marks an empty value at the next token; point at the key instead.
    if (value.IsNull() || child.loc.line == 0) child.loc = key_loc;
    Record(child);
    out->emplace(name, child);
  }
  return true;
}

const Value* Loader::Required(const Fields& fields, const Value& parent, const std::string& key) {
  const Value* v = Find(fields, key);
  if (v == nullptr) {
    Error(parent.loc, Join(parent.path, key), "missing required key '" + key + "'");
  }
  return v;
}

const Value* Loader::Find(const Fields& fields, const std::string& key) {
  const auto it = fields.find(key);
  return it == fields.end() ? nullptr : &it->second;
}

bool Loader::ReadSequence(const Value& v, const std::string& expected, std::vector<Value>* items) {
  items->clear();
  if (!v.node.IsSequence()) {
    Error(v.loc, v.path, "expected " + expected + ", got " + Describe(v.node));
    return false;
  }
  std::size_t i = 0;
  for (auto it = v.node.begin(); it != v.node.end(); ++it, ++i) {
    const YAML::Node item = *it;
    Value child{item, Index(v.path, i), ToLoc(item.Mark()), {}};
    if (item.IsNull() || child.loc.line == 0) child.loc = v.loc;
    child.key_loc = child.loc;
    Record(child);
    items->push_back(child);
  }
  return true;
}

void Loader::NotFor(const Value& key, const std::string& allowed_for, const std::string& actual) {
  Error(key.key_loc, key.path, "only for " + allowed_for + " (" + actual + ")");
}

const Value* Loader::Applicable(const Fields& fields, const char* key, bool allowed,
                                const char* allowed_for, const std::string& actual) {
  const Value* x = Find(fields, key);
  if (x != nullptr && !allowed) {
    NotFor(*x, allowed_for, actual);
    return nullptr;
  }
  return x;
}

bool Loader::ReadNumber(const Value& v, double* out) {
  *out = kNaN;
  if (!v.node.IsScalar() || !MayBeNumber(v.node)) {
    Error(v.loc, v.path, "expected a number, got " + Describe(v.node));
    return false;
  }
  double x = kNaN;
  switch (ParseNumber(v.node.Scalar(), &x)) {
    case NumberKind::kNotNumber:
      Error(v.loc, v.path, "expected a number, got " + Describe(v.node));
      return false;
    case NumberKind::kNonFinite:
      Error(v.loc, v.path, "must be a finite number (got " + v.node.Scalar() + ")");
      return false;
    case NumberKind::kOutOfRange:
      Error(v.loc, v.path,
            "must be a finite number (got " + Shorten(v.node.Scalar()) +
                ", outside the range of a double)");
      return false;
    case NumberKind::kFinite:
      break;
  }
  *out = x;
  return true;
}

bool Loader::ReadInt(const Value& v, int* out) {
  double x;
  if (!v.node.IsScalar() || !MayBeNumber(v.node) ||
      ParseNumber(v.node.Scalar(), &x) == NumberKind::kNotNumber) {
    Error(v.loc, v.path, "expected an integer, got " + Describe(v.node));
    return false;
  }
  const std::string& s = v.node.Scalar();
  if (!IsIntegerLiteral(s)) {
    Error(v.loc, v.path, "must be an integer (got " + Shorten(s) + ")");
    return false;
  }
  long long value = 0;
  const char* first = s.data() + (s[0] == '+' ? 1 : 0);
  const auto [ptr, ec] = std::from_chars(first, s.data() + s.size(), value);
  if (ec != std::errc() || ptr != s.data() + s.size() || value < std::numeric_limits<int>::min() ||
      value > std::numeric_limits<int>::max()) {
    Error(v.loc, v.path, "integer out of range (got " + Shorten(s) + ")");
    return false;
  }
  *out = static_cast<int>(value);
  return true;
}

bool Loader::ReadString(const Value& v, std::string* out) {
  if (!v.node.IsScalar()) {
    Error(v.loc, v.path, "expected a string, got " + Describe(v.node));
    return false;
  }
  *out = v.node.Scalar();
  return true;
}

bool Loader::ReadName(const Value& v, std::string* out) {
  std::string s;
  if (!ReadString(v, &s)) return false;
  if (s.empty()) {
    Error(v.loc, v.path, "must not be empty");
    return false;
  }
  *out = s;
  return true;
}

bool Loader::ReadVector(const Value& v, Eigen::VectorXd* out) {
  std::vector<Value> items;
  if (!ReadSequence(v, "a sequence of numbers", &items)) {
    out->resize(0);
    return false;
  }
  out->resize(static_cast<Eigen::Index>(items.size()));
  bool ok = true;
  for (std::size_t i = 0; i < items.size(); ++i) {
    ok = ReadNumber(items[i], &(*out)[static_cast<Eigen::Index>(i)]) && ok;
  }
  return ok;
}

void Loader::RequiredNumber(const Fields& fields, const Value& parent, const std::string& key,
                            double* out) {
  const Value* v = Required(fields, parent, key);
  if (v == nullptr) {
    *out = kNaN;
  } else {
    ReadNumber(*v, out);
  }
}

void Loader::OptionalNumber(const Fields& fields, const std::string& key, double* out) {
  if (const Value* v = Find(fields, key)) ReadNumber(*v, out);
}

template <typename T>
bool Loader::ReadEnum(const Value& v, const std::string& what,
                      const std::vector<Choice<T>>& choices, T* out) {
  std::vector<std::string> names;
  for (const Choice<T>& c : choices) names.push_back(c.name);
  if (!v.node.IsScalar()) {
    Error(v.loc, v.path,
          "expected a " + what + " (one of " + ListNames(names) + "), got " + Describe(v.node));
    return false;
  }
  for (const Choice<T>& c : choices) {
    if (v.node.Scalar() == c.name) {
      *out = c.value;
      return true;
    }
  }
  Error(v.loc, v.path,
        "unknown " + what + " '" + Shorten(v.node.Scalar()) +
            "'; valid choices: " + ListNames(names));
  return false;
}

void Loader::ReadScenario(const Value& root, Scenario* s) {
  const std::vector<std::string> keys = {"name",       "description", "dimension", "safety",
                                         "obstacles",  "agents",      "filters",   "map",
                                         "simulation", "output"};
  Fields fields;
  if (!ReadMapping(root, keys, &fields)) return;
  if (const Value* v = Required(fields, root, "name")) ReadName(*v, &s->name);
  if (const Value* v = Find(fields, "description")) ReadString(*v, &s->description);
  if (const Value* v = Find(fields, "dimension")) {
    // 0 makes Validate stop at "dimension", which this error already covers.
    if (!ReadInt(*v, &s->dimension)) s->dimension = 0;
  }
  dimension_ = s->dimension;
  if (const Value* v = Required(fields, root, "safety")) {
    ReadSafety(*v, &s->safety);
  } else {
    s->safety.D = s->safety.D_s = kNaN;
  }
  std::vector<Value> items;
  if (const Value* v = Find(fields, "obstacles")) {
    ReadSequence(*v, "a sequence of obstacles", &items);
    s->obstacles.resize(items.size());
    for (std::size_t i = 0; i < items.size(); ++i) ReadObstacle(items[i], i, &s->obstacles[i]);
  }
  if (const Value* v = Required(fields, root, "agents")) {
    ReadSequence(*v, "a sequence of agents", &items);
    s->agents.resize(items.size());
    for (std::size_t i = 0; i < items.size(); ++i) ReadAgent(items[i], i, &s->agents[i]);
  }
  if (const Value* v = Required(fields, root, "filters")) {
    ReadSequence(*v, "a sequence of filters", &items);
    s->filters.resize(items.size());
    for (std::size_t i = 0; i < items.size(); ++i) {
      ReadFilter(items[i], &s->filters[i]);
      s->filters[i].barrier = s->safety;
    }
  }
  if (const Value* v = Find(fields, "map")) ReadMap(*v, &s->map);
  if (const Value* v = Find(fields, "simulation")) ReadSimulation(*v, &s->simulation);
  // The release ramp advances by the control period (safety_filter.h).
  for (FilterParams& f : s->filters) f.braking.control_period = s->simulation.dt_control;
  // Without simulation.record_every, `run` chooses the decimation (io/trace_writer.h).
  const Value* sim = Find(fields, "simulation");
  s->record_every_auto = sim == nullptr || !sim->node.IsMap() ||
                         !static_cast<const YAML::Node&>(sim->node)["record_every"];
  if (const Value* v = Find(fields, "output")) ReadOutput(*v, s->agents, &s->output);
}

void Loader::ReadOutput(const Value& v, const std::vector<AgentSpec>& agents, OutputConfig* o) {
  Fields fields;
  if (!ReadMapping(v, {"fields", "agents"}, &fields)) {
    suppressed_.push_back(v.path);
    return;
  }
  if (const Value* f = Find(fields, "fields")) {
    std::vector<std::string> names;
    for (const EnumName<TraceField>& e : TraceFieldNames()) names.push_back(e.name);
    const std::string choices = ListNames(names) + " (t is always recorded)";
    std::vector<Value> items;
    if (ReadSequence(*f, "a sequence of trace fields (" + ListNames(names) + ")", &items)) {
      std::array<bool, kNumTraceFields> chosen{};
      std::map<std::string, std::size_t> first;
      bool ok = true;
      for (std::size_t i = 0; i < items.size(); ++i) {
        std::string name;
        if (!ReadName(items[i], &name)) {
          ok = false;
          continue;
        }
        if (name == "t") continue;  // Always recorded; listing it changes nothing.
        const auto known = std::find(names.begin(), names.end(), name);
        if (known == names.end()) {
          std::vector<std::string> with_t = names;
          with_t.push_back("t");
          Error(items[i].loc, items[i].path,
                "unknown trace field '" + Shorten(name) + "'" + Suggestion(name, with_t) +
                    "; valid fields: " + choices);
          ok = false;
          continue;
        }
        const auto seen = first.find(name);
        if (seen != first.end()) {
          Error(items[i].loc, items[i].path,
                "duplicate field '" + name + "' (already " + Index(f->path, seen->second) + ")");
          ok = false;
          continue;
        }
        first.emplace(name, i);
        chosen[known - names.begin()] = true;
      }
      if (ok) o->fields = chosen;
    }
  }
  if (const Value* a = Find(fields, "agents")) {
    std::vector<Value> items;
    if (!ReadSequence(*a, "a sequence of agent names", &items)) return;
    if (items.empty()) {
      Error(a->loc, a->path,
            "needs at least one agent name (leave out output.agents to record every agent)");
      return;
    }
    std::map<std::string, std::vector<int>> by_name;
    std::vector<std::string> all;
    for (std::size_t k = 0; k < agents.size(); ++k) {
      by_name[agents[k].name].push_back(static_cast<int>(k));
      all.push_back(agents[k].name);
    }
    // A crowd's names are listed in part: the message stays one line.
    constexpr std::size_t kListed = 8;
    std::string listed = ListNames(
        std::vector<std::string>(all.begin(), all.begin() + std::min(all.size(), kListed)));
    if (all.size() > kListed) listed += ", ... (" + std::to_string(all.size()) + " agents)";
    std::map<int, std::size_t> first;
    std::vector<int> indices;
    bool ok = true;
    for (std::size_t i = 0; i < items.size(); ++i) {
      std::string name;
      if (!ReadName(items[i], &name)) {
        ok = false;
        continue;
      }
      const auto it = by_name.find(name);
      if (it == by_name.end()) {
        Error(items[i].loc, items[i].path,
              "no agent named '" + Shorten(name) + "'" + Suggestion(name, all) +
                  "; agents: " + listed);
        ok = false;
        continue;
      }
      if (it->second.size() > 1) {
        std::vector<std::string> which;
        for (int k : it->second) which.push_back(Index("agents", k));
        Error(items[i].loc, items[i].path,
              std::to_string(it->second.size()) + " agents are named '" + name + "' (" +
                  ListNames(which) + "); give them unique names to select them");
        ok = false;
        continue;
      }
      const int k = it->second[0];
      const auto seen = first.find(k);
      if (seen != first.end()) {
        Error(items[i].loc, items[i].path,
              "duplicate agent '" + name + "' (already " + Index(a->path, seen->second) + ")");
        ok = false;
        continue;
      }
      first.emplace(k, i);
      indices.push_back(k);
    }
    if (!ok) return;
    // Recorded in scenario order, whatever the order listed.
    std::sort(indices.begin(), indices.end());
    o->agents = indices;
  }
}

void Loader::ReadSafety(const Value& v, BarrierParams* b) {
  const std::vector<std::string> keys = {"D", "D_s", "mu", "alpha_V"};
  Fields fields;
  if (!ReadMapping(v, keys, &fields)) {
    b->D = b->D_s = kNaN;
    return;
  }
  RequiredNumber(fields, v, "D", &b->D);
  RequiredNumber(fields, v, "D_s", &b->D_s);
  if (const Value* mu = Find(fields, "mu")) ReadMu(*mu, b);
  if (const Value* alpha = Find(fields, "alpha_V")) ReadAlpha(*alpha, b);
}

void Loader::ReadMu(const Value& v, BarrierParams* b) {
  const EnumNames<MuFamily>& families = MuFamilyNames();
  if (v.node.IsScalar()) {
    ReadEnum(v, "mu family", families, &b->mu);
    return;
  }
  if (!v.node.IsMap()) {
    Error(v.loc, v.path,
          "expected a family name (inverse, exponential) or a mapping {family: exponential, k: "
          "...}, got " +
              Describe(v.node));
    return;
  }
  Fields fields;
  ReadMapping(v, {"family", "k"}, &fields);
  bool family_known = true;
  if (const Value* f = Find(fields, "family")) {
    family_known = ReadEnum(*f, "mu family", families, &b->mu);
  }
  if (const Value* k = Find(fields, "k")) {
    if (family_known && b->mu != MuFamily::kExponential) {
      NotFor(*k, "the exponential mu family", std::string("this mu is ") + ToString(b->mu));
    } else {
      ReadNumber(*k, &b->mu_k);
    }
  }
}

void Loader::ReadAlpha(const Value& v, BarrierParams* b) {
  const EnumNames<AlphaFamily>& families = AlphaFamilyNames();
  double unused;
  if (v.node.IsScalar() && MayBeNumber(v.node) &&
      ParseNumber(v.node.Scalar(), &unused) != NumberKind::kNotNumber) {
    // A bare number is the gain of the linear family.
    b->alpha = AlphaFamily::kLinear;
    ReadNumber(v, &b->alpha_c);
    return;
  }
  if (!v.node.IsMap()) {
    Error(v.loc, v.path,
          "expected a number (the linear gain c) or a mapping {family: linear|cubic, c: ..., c3: "
          "...}, got " +
              Describe(v.node));
    b->alpha_c = kNaN;
    return;
  }
  Fields fields;
  ReadMapping(v, {"family", "c", "c3"}, &fields);
  bool family_known = true;
  if (const Value* f = Find(fields, "family")) {
    family_known = ReadEnum(*f, "alpha_V family", families, &b->alpha);
  }
  OptionalNumber(fields, "c", &b->alpha_c);
  if (const Value* c3 = Find(fields, "c3")) {
    if (family_known && b->alpha != AlphaFamily::kCubic) {
      NotFor(*c3, "the cubic alpha_V family", std::string("this alpha_V is ") + ToString(b->alpha));
    } else {
      ReadNumber(*c3, &b->alpha_c3);
    }
  }
}

void Loader::ReadObstacle(const Value& v, std::size_t index, ObstacleSpec* o) {
  o->name = "obstacle" + std::to_string(index);
  Fields fields;
  if (!ReadMapping(v, {"name", "position"}, &fields)) return;
  if (const Value* n = Find(fields, "name")) ReadName(*n, &o->name);
  if (const Value* p = Required(fields, v, "position")) ReadVector(*p, &o->position);
}

void Loader::ReadAgent(const Value& v, std::size_t index, AgentSpec* a) {
  a->name = "agent" + std::to_string(index);
  Fields fields;
  if (!ReadMapping(v, {"name", "position", "command", "actuation", "initial_velocity"}, &fields)) {
    return;
  }
  if (const Value* n = Find(fields, "name")) ReadName(*n, &a->name);
  if (const Value* p = Required(fields, v, "position")) ReadVector(*p, &a->position);
  if (const Value* c = Required(fields, v, "command")) {
    ReadCommand(*c, &a->command);
  } else {
    suppressed_.push_back(Join(v.path, "command"));
  }
  if (const Value* act = Find(fields, "actuation")) ReadActuation(*act, &a->actuation);
  if (const Value* iv = Find(fields, "initial_velocity")) ReadVector(*iv, &a->initial_velocity);
}

void Loader::ReadCommand(const Value& v, CommandSpec* c) {
  const EnumNames<CommandSpec::Type>& types = CommandTypeNames();
  // The keys allowed depend on the type, so read the type first.
  const std::vector<std::string> all = {"type", "velocity", "gain",     "reference",
                                        "goal", "vmax",     "tolerance"};
  if (!v.node.IsMap()) {
    Error(v.loc, v.path,
          "expected a mapping with keys " + ListNames(all) + ", got " + Describe(v.node));
    suppressed_.push_back(v.path);
    return;
  }
  Fields fields;
  ReadMapping(v, all, &fields);
  const Value* type = Required(fields, v, "type");
  if (type == nullptr || !ReadEnum(*type, "command type", types, &c->type)) {
    // Which keys a command of unknown type needs is unknown too.
    suppressed_.push_back(v.path);
    if (const Value* vel = Find(fields, "velocity")) ReadVector(*vel, &c->velocity);
    return;
  }
  const std::string actual = std::string("this command is ") + ToString(c->type);
  auto only = [&](const char* key, bool allowed, const char* allowed_for) {
    return Applicable(fields, key, allowed, allowed_for, actual);
  };
  using T = CommandSpec::Type;
  const Value* vel = only("velocity", c->type == T::kConstant, "constant commands");
  const Value* ref = only("reference", c->type == T::kTracking, "tracking commands");
  const Value* goal = only("goal", c->type == T::kGotoGoal, "goto_goal commands");
  const Value* vmax = only("vmax", c->type == T::kGotoGoal, "goto_goal commands");
  const Value* tol = only("tolerance", c->type == T::kGotoGoal, "goto_goal commands");
  const Value* gain = only("gain", c->type != T::kConstant, "tracking, goto_goal commands");
  if (gain != nullptr) ReadNumber(*gain, &c->gain);
  switch (c->type) {
    case T::kConstant:
      if ((vel = Required(fields, v, "velocity"))) ReadVector(*vel, &c->velocity);
      break;
    case T::kTracking:
      if ((ref = Required(fields, v, "reference"))) {
        ReadReference(*ref, c);
      } else {
        suppressed_.push_back(Join(v.path, "reference"));
      }
      break;
    case T::kGotoGoal:
      if ((goal = Required(fields, v, "goal"))) ReadVector(*goal, &c->goal);
      if (vmax != nullptr) ReadNumber(*vmax, &c->vmax);
      if (tol != nullptr) ReadNumber(*tol, &c->tolerance);
      break;
  }
}

void Loader::ReadReference(const Value& v, CommandSpec* c) {
  using R = CommandSpec::Reference;
  const EnumNames<R>& types = CommandReferenceNames();
  const std::vector<std::string> all = {"type",   "center", "amplitude", "phase",
                                        "period", "radius", "points"};
  Fields fields;
  if (!ReadMapping(v, all, &fields)) {
    suppressed_.push_back(v.path);
    return;
  }
  const Value* type = Required(fields, v, "type");
  if (type == nullptr || !ReadEnum(*type, "reference type", types, &c->reference)) {
    suppressed_.push_back(v.path);
    return;
  }
  const std::string actual = std::string("this reference is ") + ToString(c->reference);
  auto only = [&](const char* key, bool allowed, const char* allowed_for) {
    return Applicable(fields, key, allowed, allowed_for, actual);
  };
  const bool sin = c->reference == R::kSinusoid, circ = c->reference == R::kCircle;
  only("center", sin || circ, "sinusoid, circle references");
  only("period", sin || circ, "sinusoid, circle references");
  only("phase", sin || circ, "sinusoid, circle references");
  only("amplitude", sin, "sinusoid references");
  only("radius", circ, "circle references");
  only("points", c->reference == R::kWaypoints, "waypoints references");
  switch (c->reference) {
    case R::kSinusoid: {
      if (const Value* x = Required(fields, v, "center")) ReadVector(*x, &c->center);
      if (const Value* x = Required(fields, v, "amplitude")) ReadVector(*x, &c->amplitude);
      RequiredNumber(fields, v, "period", &c->period);
      if (const Value* x = Find(fields, "phase")) {
        ReadVector(*x, &c->phase);
      } else {
        c->phase = Eigen::VectorXd::Zero(c->center.size());
      }
      break;
    }
    case R::kCircle:
      if (const Value* x = Required(fields, v, "center")) ReadVector(*x, &c->center);
      RequiredNumber(fields, v, "radius", &c->radius);
      RequiredNumber(fields, v, "period", &c->period);
      OptionalNumber(fields, "phase", &c->circle_phase);
      break;
    case R::kWaypoints: {
      const Value* pts = Required(fields, v, "points");
      std::vector<Value> items;
      if (pts == nullptr || !ReadSequence(*pts, "a sequence of {t, position}", &items)) {
        suppressed_.push_back(Join(v.path, "points"));
        break;
      }
      for (const Value& item : items) {
        Fields pf;
        double t = kNaN;
        Eigen::VectorXd pos;
        if (ReadMapping(item, {"t", "position"}, &pf)) {
          RequiredNumber(pf, item, "t", &t);
          if (const Value* x = Required(pf, item, "position")) ReadVector(*x, &pos);
        }
        c->waypoint_times.push_back(t);
        c->waypoints.push_back(pos);
      }
      break;
    }
  }
}

bool Loader::ReadBool(const Value& v, bool* out) {
  if (v.node.IsScalar()) {
    const std::string& x = v.node.Scalar();
    if (x == "true" || x == "True" || x == "TRUE") return *out = true, true;
    if (x == "false" || x == "False" || x == "FALSE") return *out = false, true;
  }
  Error(v.loc, v.path, "expected true or false, got " + Describe(v.node));
  return false;
}

void Loader::ReadActuation(const Value& v, ActuationSpec* a) {
  using T = ActuationSpec::Type;
  const EnumNames<T>& types = ActuationTypeNames();
  const std::vector<std::string> all = {"type",
                                        "model",
                                        "A",
                                        "B",
                                        "C",
                                        "tau",
                                        "vmax",
                                        "amax",
                                        "dc_gain_tolerance",
                                        "allow_unverified",
                                        "uncertainty"};
  Fields fields;
  if (!ReadMapping(v, all, &fields)) {
    suppressed_.push_back(v.path);
    return;
  }
  const Value* type = Required(fields, v, "type");
  if (type == nullptr || !ReadEnum(*type, "actuation type", types, &a->type)) {
    suppressed_.push_back(v.path);
    return;
  }
  const std::string actual = std::string("this actuation is ") + ToString(a->type);
  auto only = [&](const char* key, bool allowed, const char* allowed_for) {
    return Applicable(fields, key, allowed, allowed_for, actual);
  };
  const bool lin = a->type == T::kLinear, sat = a->type == T::kSaturatedLag;
  const Value* model = only("model", lin, "linear actuation");
  const Value* A = only("A", lin, "linear actuation");
  const Value* B = only("B", lin, "linear actuation");
  const Value* C = only("C", lin, "linear actuation");
  const Value* tol = only("dc_gain_tolerance", lin, "linear actuation");
  const Value* allow = only("allow_unverified", lin, "linear actuation");
  const Value* tau =
      only("tau", a->type == T::kFirstOrder || sat, "first_order, saturated_lag actuation");
  const Value* vmax = only("vmax", sat, "saturated_lag actuation");
  const Value* amax = only("amax", sat, "saturated_lag actuation");
  if (const Value* u = Find(fields, "uncertainty")) ReadUncertainty(*u, a);
  switch (a->type) {
    case T::kIdeal:
      break;
    case T::kLinear:
      if (model != nullptr && (A != nullptr || B != nullptr || C != nullptr)) {
        Error(model->key_loc, model->path, "give either a model file or inline A, B, C, not both");
        suppressed_.push_back(v.path);
      } else if (model != nullptr) {
        ReadModelFile(*model, a);
      } else if (A == nullptr && B == nullptr && C == nullptr) {
        Error(v.loc, Join(v.path, "model"),
              "a linear actuation needs a model file (model: FILE) or inline A, B and C");
        suppressed_.push_back(v.path);
      } else {
        bool ok = true;
        for (const char* key : {"A", "B", "C"}) {
          const Value* m = Required(fields, v, key);
          Eigen::MatrixXd* out = key[0] == 'A' ? &a->A : key[0] == 'B' ? &a->B : &a->C;
          ok = (m != nullptr && ReadRows(*m, out)) && ok;
        }
        if (!ok) suppressed_.push_back(v.path);
      }
      if (tol != nullptr) ReadNumber(*tol, &a->dc_gain_tolerance);
      if (allow != nullptr) ReadBool(*allow, &a->allow_unverified);
      break;
    case T::kFirstOrder:
      if ((tau = Required(fields, v, "tau"))) ReadVector(*tau, &a->tau);
      break;
    case T::kSaturatedLag:
      if ((tau = Required(fields, v, "tau"))) ReadVector(*tau, &a->tau);
      if ((vmax = Required(fields, v, "vmax"))) ReadVector(*vmax, &a->vmax);
      if ((amax = Required(fields, v, "amax"))) ReadVector(*amax, &a->amax);
      break;
  }
}

void Loader::ReadUncertainty(const Value& v, ActuationSpec* a) {
  Fields fields;
  if (!ReadMapping(v, {"time_scale_sigma", "gain_sigma"}, &fields)) return;
  OptionalNumber(fields, "time_scale_sigma", &a->time_scale_sigma);
  OptionalNumber(fields, "gain_sigma", &a->gain_sigma);
}

void Loader::ReadModelFile(const Value& v, ActuationSpec* a) {
  std::string name;
  if (!ReadName(v, &name)) {
    suppressed_.push_back(v.path);
    return;
  }
  const std::string path = (name[0] == '/' || base_dir_.empty()) ? name : base_dir_ + "/" + name;
  a->model_file = path;
  auto cached = model_files_.find(path);
  if (cached == model_files_.end()) {
    ModelFile f;
    std::string text;
    f.readable = ReadInputText(path, "model file " + path, &text, &f.why);
    if (f.readable) {
      // Errors inside the model file name the model file and its own lines.
      Loader sub(path, "");
      YAML::Node doc;
      const std::size_t bad = FindNonText(text);
      if (bad != std::string::npos) {
        sub.Error(LocOfOffset(text, bad), "", NotText(text[bad]));
      } else {
        YamlParse parsed = ParseYaml(text);
        if (!parsed.ok) sub.Error(ToLoc(parsed.error_mark), "", parsed.error);
        doc = parsed.root;
      }
      if (sub.errors_.empty()) {
        Value root{doc, "", ToLoc(doc.Mark()), {}};
        root.key_loc = root.loc;
        Fields fields;
        if (sub.ReadMapping(root, {"name", "description", "A", "B", "C"}, &fields)) {
          std::string unused;
          if (const Value* n = Find(fields, "name")) sub.ReadString(*n, &unused);
          if (const Value* d = Find(fields, "description")) sub.ReadString(*d, &unused);
          if (const Value* m = sub.Required(fields, root, "A")) sub.ReadRows(*m, &f.A);
          if (const Value* m = sub.Required(fields, root, "B")) sub.ReadRows(*m, &f.B);
          if (const Value* m = sub.Required(fields, root, "C")) sub.ReadRows(*m, &f.C);
        }
      }
      f.errors = std::move(sub.errors_);
    }
    cached = model_files_.emplace(path, std::move(f)).first;
  }
  const ModelFile& f = cached->second;
  if (!f.readable) {
    Error(v.loc, v.path, f.why);
    suppressed_.push_back(v.path.substr(0, v.path.rfind('.')));
    return;
  }
  a->A = f.A;
  a->B = f.B;
  a->C = f.C;
  if (!f.errors.empty()) {
    suppressed_.push_back(v.path.substr(0, v.path.rfind('.')));
    errors_.insert(errors_.end(), f.errors.begin(), f.errors.end());
  }
}

void Loader::ReadSimulation(const Value& v, SimulationConfig* c) {
  Fields fields;
  if (!ReadMapping(
          v,
          {"dt", "dt_control", "duration", "seed", "record_every", "culling", "deadlock_breaking"},
          &fields)) {
    suppressed_.push_back(v.path);
    return;
  }
  OptionalNumber(fields, "dt", &c->dt);
  c->dt_control = c->dt;
  if (Find(fields, "dt_control") != nullptr) {
    OptionalNumber(fields, "dt_control", &c->dt_control);
  } else {
    // The default copies dt: its only possible problem is dt's, reported there.
    suppressed_.push_back(Join(v.path, "dt_control"));
  }
  OptionalNumber(fields, "duration", &c->duration);
  if (const Value* x = Find(fields, "culling")) {
    // culling: exact | none, or {mode: exact | none, near_radius: R}.
    const EnumNames<CullingConfig::Mode>& modes = CullingModeNames();
    if (x->node.IsScalar()) {
      ReadEnum(*x, "culling mode", modes, &c->culling.mode);
    } else {
      Fields cf;
      if (ReadMapping(*x, {"mode", "near_radius"}, &cf)) {
        if (const Value* m = Find(cf, "mode"))
          ReadEnum(*m, "culling mode", modes, &c->culling.mode);
        OptionalNumber(cf, "near_radius", &c->culling.near_radius);
      } else {
        suppressed_.push_back(x->path);
      }
    }
  }
  if (const Value* x = Find(fields, "deadlock_breaking")) {
    // deadlock_breaking: {rule: none | right_hand | perturb | keep_right, angle, after, hold,
    // fraction, range}.
    const EnumNames<DeadlockBreaking::Rule>& rules = DeadlockRuleNames();
    Fields bf;
    if (ReadMapping(*x, {"rule", "angle", "after", "hold", "fraction", "range"}, &bf)) {
      DeadlockBreaking& b = c->deadlock_breaking;
      if (const Value* r = Required(bf, *x, "rule")) {
        if (!ReadEnum(*r, "deadlock-breaking rule", rules, &b.rule)) suppressed_.push_back(x->path);
      }
      OptionalNumber(bf, "angle", &b.angle);
      OptionalNumber(bf, "after", &b.after);
      OptionalNumber(bf, "hold", &b.hold);
      OptionalNumber(bf, "fraction", &b.fraction);
      OptionalNumber(bf, "range", &b.range);
      if (const Value* rg = Find(bf, "range")) {
        if (b.rule != DeadlockBreaking::Rule::kKeepRight) {
          Error(rg->loc, rg->path,
                "is for rule keep_right only (the sensing range of its right-hand bias)");
        }
      }
    } else {
      suppressed_.push_back(x->path);
    }
  }
  if (const Value* x = Find(fields, "seed")) {
    int seed = 0;
    if (ReadInt(*x, &seed)) {
      if (seed < 0) {
        Error(x->loc, x->path, "must be an integer >= 0 (got " + std::to_string(seed) + ")");
      } else {
        c->seed = static_cast<std::uint64_t>(seed);
      }
    }
  }
  if (const Value* x = Find(fields, "record_every")) {
    if (!ReadInt(*x, &c->record_every)) c->record_every = 1;
  }
}

bool Loader::ApplyOverrides(YAML::Node root) {
  bool ok = true;
  for (const std::string& spec : sets_) {
    auto fail = [&](const std::string& message) {
      errors_.push_back({"--set " + spec, 0, 0, "", message, false});
      ok = false;
    };
    const std::size_t eq = spec.find('=');
    if (eq == std::string::npos || eq == 0) {
      fail("expected PATH=VALUE, e.g. agents[0].position=[-1.5,1.5]");
      continue;
    }
    const std::string path = spec.substr(0, eq);
    const YamlParse parsed_value = ParseYaml(spec.substr(eq + 1));
    if (!parsed_value.ok) {
      fail("the value is not valid YAML: " + parsed_value.error);
      continue;
    }
    YAML::Node value = parsed_value.root;
    // Split PATH into keys and [indices].
    struct Segment {
      std::string key;
      long index = -1;
    };
    std::vector<Segment> segs;
    bool parsed = true;
    for (std::size_t i = 0; i < path.size() && parsed;) {
      if (path[i] == '[') {
        const std::size_t close = path.find(']', i);
        long idx = -1;
        if (close == std::string::npos ||
            std::from_chars(path.data() + i + 1, path.data() + close, idx).ptr !=
                path.data() + close ||
            idx < 0) {
          parsed = false;
          break;
        }
        segs.push_back({"", idx});
        i = close + 1;
        // After ']': the end, '[' or '.' and a key (agents[0]position lacks the '.').
        if (i < path.size() && path[i] != '.' && path[i] != '[') {
          parsed = false;
          break;
        }
        if (i < path.size() && path[i] == '.') ++i;
        if (i == path.size() && path.back() == '.') parsed = false;
      } else {
        const std::size_t end = path.find_first_of(".[", i);
        const std::string key =
            path.substr(i, end == std::string::npos ? std::string::npos : end - i);
        if (key.empty()) parsed = false;
        segs.push_back({key, -1});
        i = end == std::string::npos ? path.size() : end + (path[end] == '.' ? 1 : 0);
        if (i == path.size() && path.back() == '.') parsed = false;  // A trailing '.'.
      }
    }
    if (!parsed || segs.empty()) {
      fail("malformed field path '" + path +
           "'; write keys joined by '.', indices as [k] followed by '.' or '[', e.g. "
           "filters[1].basis.n_p");
      continue;
    }
    YAML::Node node = root;
    std::string walked;
    bool good = true;
    for (std::size_t k = 0; k < segs.size() && good; ++k) {
      const bool last = k + 1 == segs.size();
      const Segment& sg = segs[k];
      if (sg.index >= 0) {
        const std::string here = walked + "[" + std::to_string(sg.index) + "]";
        if (!node.IsSequence()) {
          fail(path + ": " + (walked.empty() ? "the document" : walked) + " is not a sequence");
          good = false;
          break;
        }
        const long size = static_cast<long>(node.size());
        if (sg.index > size || (!last && sg.index == size)) {
          fail(path + ": " + walked + " has " + std::to_string(size) + " entries (indices 0.." +
               std::to_string(size - 1) + ")");
          good = false;
          break;
        }
        if (last) {
          if (sg.index == size) {
            node.push_back(value);
          } else {
            node[sg.index] = value;
          }
        } else {
          // reset, not operator=: assigning a Node overwrites the node it refers to
          // (here the document root) instead of rebinding the handle.
          node.reset(node[sg.index]);
        }
        walked = here;
      } else {
        const std::string here = walked.empty() ? sg.key : walked + "." + sg.key;
        if (!node.IsMap()) {
          fail(path + ": " + (walked.empty() ? "the document" : walked) + " is not a mapping");
          good = false;
          break;
        }
        if (last) {
          node[sg.key] = value;
        } else {
          const YAML::Node& cnode = node;
          if (!cnode[sg.key]) {
            // A missing key is created as what the next segment indexes.
            node[sg.key] =
                YAML::Node(segs[k + 1].index >= 0 ? YAML::NodeType::Sequence : YAML::NodeType::Map);
          }
          node.reset(node[sg.key]);
        }
        walked = here;
      }
    }
    if (good) overridden_.emplace_back(walked, spec);
  }
  return ok;
}

void Loader::ReadFilter(const Value& v, FilterParams* f) {
  const std::vector<std::string> keys = {"name", "type", "delta", "basis", "c_K", "c_P", "braking"};
  const EnumNames<FilterType>& types = FilterTypeNames();
  Fields fields;
  if (!ReadMapping(v, keys, &fields)) {
    suppressed_.push_back(v.path);
    return;
  }
  const Value* type = Required(fields, v, "type");
  const bool type_known = type != nullptr && ReadEnum(*type, "filter type", types, &f->type);
  // Without a type, the rest of this filter cannot be checked for consistency.
  if (!type_known) suppressed_.push_back(v.path);
  f->name = type_known ? ToString(f->type) : "filter";
  if (const Value* n = Find(fields, "name")) ReadName(*n, &f->name);
  const std::string actual = std::string("this filter is ") + ToString(f->type);
  if (const Value* delta = Find(fields, "delta")) {
    if (type_known && f->type == FilterType::kConventional) {
      NotFor(
          *delta,
          std::string(ToString(FilterType::kRp)) + ", " + ToString(FilterType::kRprf) + " filters",
          actual);
    } else {
      ReadNumber(*delta, &f->delta);
    }
  }
  // basis, c_K and c_P: RPRF only.
  const bool rprf_keys_allowed = !type_known || f->type == FilterType::kRprf;
  const std::string rprf_filters = std::string(ToString(FilterType::kRprf)) + " filters";
  auto rprf_only = [&](const char* key) {
    return Applicable(fields, key, rprf_keys_allowed, rprf_filters.c_str(), actual);
  };
  if (const Value* c_K = rprf_only("c_K")) ReadNumber(*c_K, &f->c_K);
  if (const Value* c_P = rprf_only("c_P")) ReadNumber(*c_P, &f->c_P);
  if (const Value* basis = rprf_only("basis")) ReadBasis(*basis, f);
  if (const Value* braking = rprf_only("braking")) ReadBraking(*braking, &f->braking);
}

void Loader::ReadBraking(const Value& v, BrakingPolicy* b) {
  const EnumNames<BrakingRelease>& releases = BrakingReleaseNames();
  Fields fields;
  if (!ReadMapping(v, {"release", "ramp", "margin"}, &fields)) {
    suppressed_.push_back(v.path);
    return;
  }
  if (const Value* r = Find(fields, "release")) {
    if (!ReadEnum(*r, "braking release", releases, &b->release)) suppressed_.push_back(v.path);
  }
  OptionalNumber(fields, "ramp", &b->ramp);
  OptionalNumber(fields, "margin", &b->margin);
}

void Loader::ReadBasis(const Value& v, FilterParams* f) {
  const EnumNames<BasisType>& types = BasisTypeNames();
  Fields fields;
  if (!ReadMapping(v, {"type", "n_p", "rows", "c_A"}, &fields)) {
    suppressed_.push_back(v.path);
    return;
  }
  f->basis = BasisType::kPolygon;
  if (const Value* t = Find(fields, "type")) {
    if (!ReadEnum(*t, "basis type", types, &f->basis)) {
      suppressed_.push_back(v.path);
      return;
    }
  }
  const std::string actual = std::string("this basis is ") + ToString(f->basis);
  const Value* n_p = Find(fields, "n_p");
  const Value* rows = Find(fields, "rows");
  const Value* c_A = Find(fields, "c_A");
  if (f->basis == BasisType::kExplicit) {
    if (n_p != nullptr) {
      NotFor(*n_p, "polygon, fibonacci bases",
             actual + "; its n_p is the number of entries of rows");
    }
    rows = Required(fields, v, "rows");
    if (rows == nullptr || !ReadRows(*rows, &f->basis_rows)) {
      suppressed_.push_back(Join(v.path, "rows"));
    }
    f->n_p = static_cast<int>(f->basis_rows.rows());
    RequiredNumber(fields, v, "c_A", &f->c_A);
    return;
  }
  if (rows != nullptr) NotFor(*rows, "explicit bases", actual);
  if (c_A != nullptr) {
    NotFor(*c_A, "explicit bases", actual + ", which computes its own c_A");
  }
  if (f->basis == BasisType::kFibonacci) n_p = Required(fields, v, "n_p");
  if (n_p == nullptr) return;  // Polygon default n_p, or missing (reported).
  // 0 fails Validate's n_p check, which this error already covers.
  if (!ReadInt(*n_p, &f->n_p)) {
    f->n_p = 0;
  } else if (f->basis == BasisType::kPolygon && f->n_p > kMaxPolygonSides) {
    Error(n_p->loc, n_p->path,
          "must be at most " + std::to_string(kMaxPolygonSides) + " (got " +
              std::to_string(f->n_p) + ")");
    f->n_p = 0;
  }
}

bool Loader::ReadRows(const Value& v, Eigen::MatrixXd* out) {
  std::vector<Value> items;
  if (!ReadSequence(v, "a sequence of rows (each a sequence of numbers)", &items)) return false;
  if (items.empty() || items.size() > static_cast<std::size_t>(kMaxExplicitRows)) {
    Error(v.loc, v.path,
          "needs 1 to " + std::to_string(kMaxExplicitRows) + " rows (got " +
              std::to_string(items.size()) + ")");
    return false;
  }
  std::vector<Eigen::VectorXd> rows(items.size());
  bool ok = true;
  for (std::size_t i = 0; i < items.size(); ++i) {
    ok = ReadVector(items[i], &rows[i]) && ok;
    if (i > 0 && rows[i].size() != rows[0].size() && items[i].node.IsSequence() &&
        items[0].node.IsSequence()) {
      Error(items[i].loc, items[i].path,
            "has " + std::to_string(rows[i].size()) + " entries but rows[0] has " +
                std::to_string(rows[0].size()) + "; every row needs the same length");
      ok = false;
    }
  }
  if (!ok) return false;
  out->resize(static_cast<Eigen::Index>(rows.size()), rows[0].size());
  for (std::size_t i = 0; i < rows.size(); ++i) {
    out->row(static_cast<Eigen::Index>(i)) = rows[i].transpose();
  }
  return true;
}

void Loader::ReadMap(const Value& v, MapConfig* m) {
  Fields fields;
  m->enabled = true;
  if (!ReadMapping(v, {"agent", "x", "y", "feasible_sets_at", "feasible_box"}, &fields)) {
    suppressed_.push_back(v.path);
    return;
  }
  if (const Value* a = Find(fields, "agent")) {
    if (!ReadInt(*a, &m->agent)) m->agent = 0;
  }
  GridSpec& g = m->grid;
  if (const Value* x = Required(fields, v, "x")) {
    ReadGridAxis(*x, &g.x_min, &g.x_max, &g.nx);
  } else {
    suppressed_.push_back(Join(v.path, "x"));
  }
  if (const Value* y = Required(fields, v, "y")) {
    ReadGridAxis(*y, &g.y_min, &g.y_max, &g.ny);
  } else {
    suppressed_.push_back(Join(v.path, "y"));
  }
  if (const Value* p = Find(fields, "feasible_sets_at")) {
    m->has_feasible_point = true;
    Eigen::VectorXd q;
    if (ReadVector(*p, &q)) {
      if (q.size() == 2) {
        m->feasible_point = {q[0], q[1]};
      } else {
        Error(p->loc, p->path,
              "expected [x, y] (2 numbers), got " + std::to_string(q.size()) + " entries");
      }
    }
  }
  OptionalNumber(fields, "feasible_box", &m->feasible_box);
}

void Loader::ReadGridAxis(const Value& v, double* min, double* max, int* n) {
  *min = *max = kNaN;
  *n = 0;
  std::vector<Value> items;
  if (!ReadSequence(v, "a sequence [min, max, number_of_points]", &items)) return;
  if (items.size() != 3) {
    Error(
        v.loc, v.path,
        "expected [min, max, number_of_points], got " + std::to_string(items.size()) + " entries");
    return;
  }
  ReadNumber(items[0], min);
  ReadNumber(items[1], max);
  if (!ReadInt(items[2], n)) *n = 0;
}

Loc Loader::LocOfPath(std::string path) const {
  for (;;) {
    const auto it = locs_.find(path);
    if (it != locs_.end()) return it->second;
    if (path.empty()) return {};
    const std::size_t cut = path.find_last_of(".[");
    path = cut == std::string::npos ? std::string() : path.substr(0, cut);
  }
}

bool Loader::Suppressed(const std::string& path) const {
  auto related = [&](const std::string& q) {
    return q == path || IsPathPrefix(q, path) || IsPathPrefix(path, q);
  };
  for (const LoadMessage& e : errors_) {
    if (related(e.path)) return true;
  }
  return std::any_of(suppressed_.begin(), suppressed_.end(), related);
}

void Loader::AddValidation(const Scenario& s) {
  std::vector<LoadMessage> found;
  for (const Problem& p : s.Validate()) {
    // A problem on a field that already has an error is a consequence of it.
    if (Suppressed(p.path)) continue;
    found.push_back(At(LocOfPath(p.path), p.path, p.message, p.warning));
  }
  for (LoadMessage& m : found) (m.warning ? warnings_ : errors_).push_back(std::move(m));
}

void Loader::Finish(LoadResult* result) {
  auto by_location = [](const LoadMessage& a, const LoadMessage& b) {
    return std::make_pair(a.line, a.column) < std::make_pair(b.line, b.column);
  };
  std::stable_sort(errors_.begin(), errors_.end(), by_location);
  std::stable_sort(warnings_.begin(), warnings_.end(), by_location);
  if (errors_.size() > kMaxErrors) {
    const std::size_t more = errors_.size() - kMaxErrors;
    errors_.resize(kMaxErrors);
    errors_.push_back({file_, 0, 0, "", "... and " + std::to_string(more) + " more errors", false});
  }
  result->errors = std::move(errors_);
  result->warnings = std::move(warnings_);
}

void Loader::Run(const std::string& text, LoadResult* result) {
  result->scenario.text = text;
  const std::size_t bad = FindNonText(text);
  if (bad != std::string::npos) {
    Error(LocOfOffset(text, bad), "", NotText(text[bad]));
    Finish(result);
    return;
  }
  DocumentScanner scan;
  YAML::Node document;
  try {
    scan.Scan(text, 3);
    if (scan.stuck) {
      const YAML::Mark& m = scan.starts.back();
      const std::size_t at = static_cast<std::size_t>(std::max(m.pos, 0));
      Error(ToLoc(m), "",
            "YAML syntax error: unexpected '" + text.substr(std::min(at, text.size()), 1) + "'");
      Finish(result);
      return;
    }
    if (!scan.starts.empty()) document = YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    Error(ToLoc(e.mark), "", "YAML syntax error: " + e.msg);
    Finish(result);
    return;
  }
  if (scan.starts.empty() || document.IsNull()) {
    Error({}, "", "empty scenario file (no YAML content, only blank lines or comments)");
    Finish(result);
    return;
  }
  if (scan.starts.size() > 1) {
    Error(ToLoc(scan.starts[1]), "",
          "a scenario file holds one YAML document; found a second one (after '---')");
  }
  if (!sets_.empty()) {
    if (!document.IsMap() || !ApplyOverrides(document)) {
      if (!document.IsMap()) Error(ToLoc(document.Mark()), "", "the top level must be a mapping");
      Finish(result);
      return;
    }
    result->scenario.text += "\n# with overrides (safeqp --set):\n";
    for (const std::string& spec : sets_) result->scenario.text += "#   " + spec + "\n";
  }
  Value root{document, "", ToLoc(document.Mark()), {}};
  root.key_loc = root.loc;
  Record(root);
  if (!root.node.IsMap()) {
    Error(root.loc, "",
          "the top level must be a mapping with keys name, safety, agents, filters, ...; got " +
              Describe(root.node));
    Finish(result);
    return;
  }
  ReadScenario(root, &result->scenario);
  AddValidation(result->scenario);
  Finish(result);
}

LoadResult Load(const std::string& text, const std::string& file, const std::string& source_path,
                const std::string& base_dir, const std::vector<std::string>& sets) {
  LoadResult result;
  result.scenario.source_path = source_path;
  if (text.size() > kMaxFileBytes) {
    result.errors.push_back({file, 0, 0, "", TooLarge(), false});
    return result;
  }
  try {
    Loader(file, base_dir, sets).Run(text, &result);
  } catch (const std::exception& e) {
    // Not expected (yaml-cpp parser errors are handled in Run); never escapes.
    result.errors.push_back(
        {file, 0, 0, "", std::string("internal error while loading: ") + e.what(), false});
  } catch (...) {
    result.errors.push_back({file, 0, 0, "", "internal error while loading", false});
  }
  return result;
}

}  // namespace

LoadResult LoadScenarioFile(const std::string& path, const std::vector<std::string>& sets) {
  std::string text, why;
  if (!ReadInputText(path, "scenario file", &text, &why)) {
    LoadResult result;
    result.scenario.source_path = path;
    result.errors.push_back({path, 0, 0, "", why, false});
    return result;
  }
  return LoadScenarioText(text, path, sets);
}

LoadResult LoadScenarioText(const std::string& text, const std::string& path,
                            const std::vector<std::string>& sets) {
  const std::size_t slash = path.rfind('/');
  const std::string dir = slash == std::string::npos ? "." : path.substr(0, slash == 0 ? 1 : slash);
  return Load(text, path, path, dir, sets);
}

LoadResult LoadScenarioString(const std::string& text, const std::string& name,
                              const std::vector<std::string>& sets) {
  return Load(text, name, "", ".", sets);
}

}  // namespace safeqp
