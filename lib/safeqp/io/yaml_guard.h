// The one way safeqp's readers parse YAML text with yaml-cpp.
//
// yaml-cpp 0.7 loops forever, allocating without bound, on some texts whose
// first token no document consumes (a file holding only " ," is one):
// YAML::Load / LoadAll never return. ParseYaml first walks the documents with
// an event handler and stops when a document starts where the previous one
// did (no progress), reporting a located syntax error instead; only then does
// it build the node tree. Every reader (scenario, model file, sweep, journal,
// identification and replay configs, benchmark suites) goes through it.
#ifndef SAFEQP_IO_YAML_GUARD_H_
#define SAFEQP_IO_YAML_GUARD_H_

#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

#include <string>
#include <vector>

namespace safeqp {

/// Walks the documents of a text without building nodes. Not thread-safe.
class YamlDocumentScanner : public YAML::EventHandler {
 public:
  /// Scans at most `max_documents` documents of `text`. Throws YAML::ParserException.
  void Scan(const std::string& text, int max_documents);

  std::vector<YAML::Mark> starts;  ///< Start of each document scanned.
  bool stuck = false;              ///< A token no document consumes follows starts.back().

  void OnDocumentStart(const YAML::Mark& mark) override { starts.push_back(mark); }
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark&, YAML::anchor_t) override {}
  void OnAlias(const YAML::Mark&, YAML::anchor_t) override {}
  void OnScalar(const YAML::Mark&, const std::string&, YAML::anchor_t,
                const std::string&) override {}
  void OnSequenceStart(const YAML::Mark&, const std::string&, YAML::anchor_t,
                       YAML::EmitterStyle::value) override {}
  void OnSequenceEnd() override {}
  void OnMapStart(const YAML::Mark&, const std::string&, YAML::anchor_t,
                  YAML::EmitterStyle::value) override {}
  void OnMapEnd() override {}
};

/// A parsed text: its first document and where the others start.
struct YamlParse {
  bool ok = true;
  YAML::Mark error_mark;  ///< 0-based line/column of the error (pos -1: unknown).
  std::string error;      ///< "YAML syntax error: ..." when !ok.
  YAML::Node root;        ///< The first document; a null node when there is none.
  /// Starts of the documents found (at most max_documents + 1 are looked for).
  std::vector<YAML::Mark> documents;
};

/// Parses the first document of `text` after checking, with
/// YamlDocumentScanner, that yaml-cpp terminates on it. Looks for up to
/// `max_documents` + 1 documents so that the caller can refuse extra ones.
/// Never throws; never hangs.
YamlParse ParseYaml(const std::string& text, int max_documents = 1);

/// Largest input text file the readers accept (16 MiB): far above any real
/// scenario, sweep or config, and small enough to refuse at once what is not one.
constexpr std::size_t kMaxInputTextBytes = std::size_t{16} << 20;

/// Reads a whole input text file. False with *why ("is a directory, not a
/// sweep file", "cannot open: No such file or directory", "larger than 16 MB
/// ...") where `what` names the kind of file ("sweep file").
bool ReadInputText(const std::string& path, const std::string& what, std::string* text,
                   std::string* why, std::size_t max_bytes = kMaxInputTextBytes);

}  // namespace safeqp

#endif  // SAFEQP_IO_YAML_GUARD_H_
