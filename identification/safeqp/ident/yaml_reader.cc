#include "safeqp/ident/yaml_reader.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>

#include "safeqp/io/yaml_guard.h"

namespace safeqp::ident {

namespace {

std::string Describe(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Null:
      return "nothing (null)";
    case YAML::NodeType::Scalar:
      return "'" + (n.Scalar().size() > 40 ? n.Scalar().substr(0, 40) + "..." : n.Scalar()) + "'";
    case YAML::NodeType::Sequence:
      return "a sequence";
    case YAML::NodeType::Map:
      return "a mapping";
    default:
      return "nothing";
  }
}

std::string Join(const std::string& parent, const std::string& key) {
  return parent.empty() ? key : parent + "." + key;
}

std::string ListNames(const std::vector<std::string>& names) {
  std::string s;
  for (size_t i = 0; i < names.size(); ++i) s += (i ? ", " : "") + names[i];
  return s;
}

YamlValue Child(const YAML::Node& n, const std::string& path, const YamlValue& fallback) {
  YamlValue v{n, path, n.Mark().line + 1, n.Mark().column + 1};
  if (n.Mark().line < 0 || n.IsNull()) {
    v.line = fallback.line;
    v.column = fallback.column;
  }
  return v;
}

}  // namespace

bool YamlReader::LoadFile(const std::string& path, YamlValue* root) {
  // The reader every input file goes through (io/yaml_guard.h): directories,
  // unreadable files and the size limit.
  std::string text, why;
  if (!ReadInputText(path, "YAML file", &text, &why)) {
    Error(0, 0, "", why);
    return false;
  }
  int line = 1, col = 1;
  for (const char c : text) {
    if (c == '\0' ||
        (static_cast<unsigned char>(c) < 0x20 && c != '\n' && c != '\r' && c != '\t')) {
      Error(line, col, "", "not a text file (control character found)");
      return false;
    }
    if (c == '\n') {
      ++line;
      col = 1;
    } else {
      ++col;
    }
  }
  return LoadString(text, root);
}

bool YamlReader::LoadString(const std::string& text, YamlValue* root) {
  // Through io/yaml_guard.h: yaml-cpp never returns on some texts (" ,").
  const YamlParse parsed = ParseYaml(text);
  if (!parsed.ok) {
    Error(std::max(1, parsed.error_mark.line + 1), std::max(1, parsed.error_mark.column + 1), "",
          parsed.error);
    return false;
  }
  if (parsed.documents.size() > 1) {
    Error(parsed.documents[1].line + 1, parsed.documents[1].column + 1, "",
          "the file holds more than one YAML document; expected exactly one");
    return false;
  }
  const YAML::Node doc = parsed.root;
  *root = YamlValue{doc, "", std::max(1, doc.Mark().line + 1), std::max(1, doc.Mark().column + 1)};
  return true;
}

bool YamlReader::Mapping(const YamlValue& v, const std::vector<std::string>& allowed,
                         YamlFields* out) {
  out->clear();
  if (!v.node.IsMap()) {
    Error(v, "expected a mapping with keys " + ListNames(allowed) + ", got " + Describe(v.node));
    return false;
  }
  bool ok = true;
  for (auto it = v.node.begin(); it != v.node.end(); ++it) {
    const YAML::Node key = it->first;
    YamlValue kv{key, v.path, key.Mark().line + 1, key.Mark().column + 1};
    if (!key.IsScalar()) {
      Error(kv, "keys must be names, got " + Describe(key));
      ok = false;
      continue;
    }
    const std::string& name = key.Scalar();
    kv.path = Join(v.path, name);
    if (std::find(allowed.begin(), allowed.end(), name) == allowed.end()) {
      Error(kv, "unknown key '" + name + "'; allowed keys: " + ListNames(allowed));
      ok = false;
      continue;
    }
    if (out->count(name)) {
      Error(kv, "duplicate key '" + name + "' (first given at line " +
                    std::to_string(out->at(name).line) + ")");
      ok = false;
      continue;
    }
    out->emplace(name, Child(it->second, kv.path, kv));
  }
  return ok;
}

const YamlValue* YamlReader::Find(const YamlFields& f, const std::string& key) const {
  const auto it = f.find(key);
  return it == f.end() ? nullptr : &it->second;
}

const YamlValue* YamlReader::Required(const YamlFields& f, const YamlValue& parent,
                                      const std::string& key) {
  const YamlValue* v = Find(f, key);
  if (v == nullptr)
    Error(parent.line, parent.column, Join(parent.path, key), "missing required key '" + key + "'");
  return v;
}

bool YamlReader::Number(const YamlValue& v, double* out) {
  if (!v.node.IsScalar()) {
    Error(v, "expected a number, got " + Describe(v.node));
    return false;
  }
  const std::string& s = v.node.Scalar();
  if (v.node.Tag() == "!") {
    Error(v, "expected a number, got the quoted string '" + s + "'");
    return false;
  }
  const char* b = s.c_str();
  char* e = nullptr;
  errno = 0;
  const double d = std::strtod(b, &e);
  if (s.empty() || e == b || *e != '\0' || errno == ERANGE) {
    Error(v, "expected a number, got " + Describe(v.node));
    return false;
  }
  if (!std::isfinite(d)) {
    Error(v, "must be a finite number (got " + s + ")");
    return false;
  }
  *out = d;
  return true;
}

bool YamlReader::Int(const YamlValue& v, long* out) {
  double d;
  if (!Number(v, &d)) return false;
  if (d != std::floor(d) || std::fabs(d) > 1e15) {
    Error(v, "expected an integer, got " + v.node.Scalar());
    return false;
  }
  *out = static_cast<long>(d);
  return true;
}

bool YamlReader::Bool(const YamlValue& v, bool* out) {
  if (v.node.IsScalar()) {
    const std::string& s = v.node.Scalar();
    if (s == "true" || s == "false") {
      *out = s == "true";
      return true;
    }
  }
  Error(v, "expected true or false, got " + Describe(v.node));
  return false;
}

bool YamlReader::String(const YamlValue& v, std::string* out) {
  if (!v.node.IsScalar() || v.node.Scalar().empty()) {
    Error(v, "expected a non-empty string, got " + Describe(v.node));
    return false;
  }
  *out = v.node.Scalar();
  return true;
}

bool YamlReader::StringList(const YamlValue& v, std::vector<std::string>* out) {
  out->clear();
  if (v.node.IsScalar()) {
    std::string s;
    if (!String(v, &s)) return false;
    out->push_back(s);
    return true;
  }
  std::vector<YamlValue> items;
  if (!Sequence(v, &items)) return false;
  bool ok = !items.empty();
  if (items.empty()) Error(v, "expected at least one name");
  for (const YamlValue& item : items) {
    std::string s;
    if (String(item, &s)) {
      out->push_back(s);
    } else {
      ok = false;
    }
  }
  return ok;
}

bool YamlReader::Enum(const YamlValue& v, const std::vector<std::string>& choices,
                      std::string* out) {
  std::string s;
  if (!v.node.IsScalar()) {
    Error(v, "expected one of " + ListNames(choices) + ", got " + Describe(v.node));
    return false;
  }
  s = v.node.Scalar();
  if (std::find(choices.begin(), choices.end(), s) == choices.end()) {
    Error(v, "unknown value '" + s + "'; expected one of " + ListNames(choices));
    return false;
  }
  *out = s;
  return true;
}

bool YamlReader::Sequence(const YamlValue& v, std::vector<YamlValue>* items) {
  items->clear();
  if (!v.node.IsSequence()) {
    Error(v, "expected a sequence, got " + Describe(v.node));
    return false;
  }
  for (std::size_t i = 0; i < v.node.size(); ++i) {
    items->push_back(Child(v.node[i], v.path + "[" + std::to_string(i) + "]", v));
  }
  return true;
}

bool YamlReader::Rows(const YamlValue& v, Eigen::MatrixXd* out) {
  std::vector<YamlValue> rows;
  if (!v.node.IsSequence() || v.node.size() == 0) {
    Error(v, "expected a non-empty sequence of rows (each a sequence of numbers), got " +
                 Describe(v.node));
    return false;
  }
  Sequence(v, &rows);
  std::vector<std::vector<double>> values(rows.size());
  bool ok = true;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    std::vector<YamlValue> items;
    if (!rows[i].node.IsSequence()) {
      Error(rows[i], "expected a row (a sequence of numbers), got " + Describe(rows[i].node));
      ok = false;
      continue;
    }
    Sequence(rows[i], &items);
    for (const YamlValue& item : items) {
      double d = 0.0;
      ok = Number(item, &d) && ok;
      values[i].push_back(d);
    }
    if (i > 0 && ok && values[i].size() != values[0].size()) {
      Error(rows[i], "has " + std::to_string(values[i].size()) + " entries but row 0 has " +
                         std::to_string(values[0].size()) + "; every row needs the same length");
      ok = false;
    }
  }
  if (!ok) return false;
  if (values[0].empty()) {
    Error(v, "rows must not be empty");
    return false;
  }
  out->resize(static_cast<Eigen::Index>(values.size()),
              static_cast<Eigen::Index>(values[0].size()));
  for (std::size_t i = 0; i < values.size(); ++i) {
    for (std::size_t j = 0; j < values[i].size(); ++j) (*out)(i, j) = values[i][j];
  }
  return true;
}

void YamlReader::Error(const YamlValue& v, const std::string& message) {
  Error(v.line, v.column, v.path, message);
}

void YamlReader::Warning(const YamlValue& v, const std::string& message) {
  LoadMessage m{file_, v.line, v.column, v.path, message, true};
  warnings_.push_back(m);
}

void YamlReader::Error(int line, int column, const std::string& path, const std::string& message) {
  LoadMessage m{file_, line, column, path, message, false};
  errors_.push_back(m);
}

std::string DirOf(const std::string& path) {
  const auto slash = path.rfind('/');
  return slash == std::string::npos ? "" : path.substr(0, slash);
}

std::string Resolve(const std::string& dir, const std::string& name) {
  return (name.empty() || name[0] == '/' || dir.empty()) ? name : dir + "/" + name;
}

}  // namespace safeqp::ident
