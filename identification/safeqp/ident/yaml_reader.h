// A small located YAML reader for the identification module's files (model
// files, identification configs). Every error carries file, line and column
// (1-based, from yaml-cpp's Mark) and a field path, in the LoadMessage format
// of the scenario loader. Unknown keys are errors. Nothing here throws.
// Not thread-safe (one reader per file).
#ifndef SAFEQP_IDENT_YAML_READER_H_
#define SAFEQP_IDENT_YAML_READER_H_

#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <map>
#include <string>
#include <vector>

#include "safeqp/core/enum_names.h"
#include "safeqp/io/scenario_loader.h"

namespace safeqp::ident {

/// A node with its field path and location.
struct YamlValue {
  YAML::Node node;
  std::string path;
  int line = 0, column = 0;  ///< 1-based; 0 unknown.
};

/// Key -> value of a mapping read by YamlReader::Mapping.
using YamlFields = std::map<std::string, YamlValue>;

class YamlReader {
 public:
  /// `file` names the file in messages.
  explicit YamlReader(std::string file) : file_(std::move(file)) {}

  /// Reads a whole file (size limited to 16 MB, text only); false on error.
  bool LoadFile(const std::string& path, YamlValue* root);
  /// Parses text; false on a syntax error.
  bool LoadString(const std::string& text, YamlValue* root);

  /// Reads a mapping whose keys must be in `allowed`.
  bool Mapping(const YamlValue& v, const std::vector<std::string>& allowed, YamlFields* out);
  /// The field or nullptr (Required reports a missing key at the parent).
  const YamlValue* Find(const YamlFields& f, const std::string& key) const;
  const YamlValue* Required(const YamlFields& f, const YamlValue& parent, const std::string& key);

  bool Number(const YamlValue& v, double* out);
  bool Int(const YamlValue& v, long* out);
  bool Bool(const YamlValue& v, bool* out);
  bool String(const YamlValue& v, std::string* out);
  /// A string or a sequence of strings.
  bool StringList(const YamlValue& v, std::vector<std::string>* out);
  /// One of `choices`.
  bool Enum(const YamlValue& v, const std::vector<std::string>& choices, std::string* out);
  /// One of the names of `table` (the same messages as Enum); *out its enumerator.
  template <typename T>
  bool EnumOf(const YamlValue& v, const EnumNames<T>& table, T* out) {
    std::vector<std::string> names;
    for (const EnumName<T>& e : table) names.push_back(e.name);
    std::string s;
    return Enum(v, names, &s) && StringToEnum(table, s, out);
  }
  /// A sequence of rows of numbers, all rows the same length.
  bool Rows(const YamlValue& v, Eigen::MatrixXd* out);
  /// The items of a sequence.
  bool Sequence(const YamlValue& v, std::vector<YamlValue>* items);

  void Error(const YamlValue& v, const std::string& message);
  void Warning(const YamlValue& v, const std::string& message);
  void Error(int line, int column, const std::string& path, const std::string& message);

  const std::vector<LoadMessage>& errors() const { return errors_; }
  const std::vector<LoadMessage>& warnings() const { return warnings_; }
  const std::string& file() const { return file_; }

 private:
  std::string file_;
  std::vector<LoadMessage> errors_, warnings_;
};

/// The folder of a config file ("" for a bare name): relative paths in the
/// config are read from there.
std::string DirOf(const std::string& path);
/// `name` relative to `dir` (unchanged when absolute, empty, or dir is "").
std::string Resolve(const std::string& dir, const std::string& name);

}  // namespace safeqp::ident

#endif  // SAFEQP_IDENT_YAML_READER_H_
