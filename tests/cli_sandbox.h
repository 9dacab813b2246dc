// Running the built `safeqp` executable (SAFEQP_BINARY) from a test: a fresh
// temporary working directory per case, stdout and stderr captured to files
// outside it (so the directory listing shows exactly what the command wrote).
// Shared by the CLI test files; everything is in an anonymous namespace.
#ifndef SAFEQP_TESTS_CLI_SANDBOX_H_
#define SAFEQP_TESTS_CLI_SANDBOX_H_

#include <sys/wait.h>

#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

inline std::string SourcePath(const std::string& relative) {
  return std::string(SAFEQP_SOURCE_DIR) + "/" + relative;
}

inline std::string ReadText(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

/// Single-quotes `s` for the shell.
inline std::string Quote(const std::string& s) {
  std::string out = "'";
  for (const char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

struct Result {
  int code = -1;  ///< Exit code; -1 when the process did not exit normally.
  std::string out, err;
};

/// A temporary directory: `work` is the command's working directory, `logs`
/// holds the captured output. Removed on destruction.
class Sandbox {
 public:
  Sandbox() {
    std::string pattern = (fs::temp_directory_path() / "safeqp_cli_XXXXXX").string();
    REQUIRE(mkdtemp(pattern.data()) != nullptr);
    root_ = pattern;
    fs::create_directory(work());
    fs::create_directory(root_ / "logs");
  }
  ~Sandbox() {
    std::error_code ec;
    fs::remove_all(root_, ec);
  }
  Sandbox(const Sandbox&) = delete;
  Sandbox& operator=(const Sandbox&) = delete;

  fs::path work() const { return root_ / "work"; }

  /// Runs `safeqp ARGS...` in work().
  Result Run(const std::vector<std::string>& args) const {
    INFO("the safeqp executable is built by the safeqp target");
    REQUIRE(fs::exists(SAFEQP_BINARY));
    const fs::path out = root_ / "logs" / "stdout", err = root_ / "logs" / "stderr";
    std::string cmd = "cd " + Quote(work().string()) + " && " + Quote(SAFEQP_BINARY);
    for (const std::string& a : args) cmd += " " + Quote(a);
    cmd += " >" + Quote(out.string()) + " 2>" + Quote(err.string()) + " </dev/null";
    const int status = std::system(cmd.c_str());
    Result r;
    if (status != -1 && WIFEXITED(status)) r.code = WEXITSTATUS(status);
    r.out = ReadText(out);
    r.err = ReadText(err);
    return r;
  }

  /// Names of the files in work().
  std::set<std::string> Files() const {
    std::set<std::string> names;
    for (const auto& e : fs::directory_iterator(work())) names.insert(e.path().filename().string());
    return names;
  }

 private:
  fs::path root_;
};

inline std::string Show(const Result& r) {
  return "exit " + std::to_string(r.code) + "\n--- stdout\n" + r.out + "--- stderr\n" + r.err;
}

}  // namespace

#endif  // SAFEQP_TESTS_CLI_SANDBOX_H_
