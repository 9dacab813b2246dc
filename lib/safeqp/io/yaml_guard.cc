#include "safeqp/io/yaml_guard.h"

#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <sstream>

namespace safeqp {

void YamlDocumentScanner::Scan(const std::string& text, int max_documents) {
  std::istringstream in(text);
  YAML::Parser parser(in);
  while (static_cast<int>(starts.size()) < max_documents && parser.HandleNextDocument(*this)) {
    const std::size_t n = starts.size();
    if (n >= 2 && starts[n - 1].pos == starts[n - 2].pos) {
      stuck = true;
      starts.pop_back();
      return;
    }
  }
}

YamlParse ParseYaml(const std::string& text, int max_documents) {
  YamlParse out;
  YamlDocumentScanner scan;
  try {
    // One more than wanted to see a second document, and one more again to
    // see a stuck token after the last one.
    scan.Scan(text, std::max(1, max_documents) + 2);
    if (scan.stuck) {
      const YAML::Mark& m = scan.starts.back();
      const std::size_t at = static_cast<std::size_t>(std::max(m.pos, 0));
      out.ok = false;
      out.error_mark = m;
      out.error =
          "YAML syntax error: unexpected '" + text.substr(std::min(at, text.size()), 1) + "'";
      return out;
    }
    out.documents = scan.starts;
    if (!scan.starts.empty()) out.root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    out.ok = false;
    out.error_mark = e.mark;
    out.error = "YAML syntax error: " + e.msg;
    out.root = YAML::Node();
  }
  return out;
}

bool ReadInputText(const std::string& path, const std::string& what, std::string* text,
                   std::string* why, std::size_t max_bytes) {
  struct stat st;
  if (::stat(path.c_str(), &st) != 0) {
    *why = "cannot open " + what + ": " + std::strerror(errno);
    return false;
  }
  if (S_ISDIR(st.st_mode)) {
    *why = "is a directory, not a " + what;
    return false;
  }
  const std::string limit = std::to_string(max_bytes >> 20) + " MB";
  if (S_ISREG(st.st_mode) && static_cast<std::uint64_t>(st.st_size) > max_bytes) {
    *why = what + " is larger than " + limit + " (" + std::to_string(st.st_size >> 20) +
           " MB); not a " + what + " safeqp can read";
    return false;
  }
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) {
    *why = "cannot open " + what + ": " + std::strerror(errno);
    return false;
  }
  text->clear();
  char buffer[65536];
  std::size_t got;
  errno = 0;
  while ((got = std::fread(buffer, 1, sizeof(buffer), f)) > 0) {
    text->append(buffer, got);
    if (text->size() > max_bytes) {
      std::fclose(f);
      *why = what + " is larger than " + limit + "; not a " + what + " safeqp can read";
      return false;
    }
  }
  const int read_errno = errno;
  const bool read_error = std::ferror(f) != 0;
  std::fclose(f);
  if (read_error) {
    *why = "cannot read " + what + ": " + std::strerror(read_errno);
    return false;
  }
  return true;
}

}  // namespace safeqp
