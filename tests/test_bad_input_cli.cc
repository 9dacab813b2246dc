// Bad command lines of every subcommand (tests/fixtures/cli/cases.txt): each
// case runs `safeqp` in a fresh directory holding a copy of
// tests/fixtures/cli/, and must exit with the case's code (2 bad input),
// print the case's fragment on stderr, and leave the directory exactly as it
// was: nothing overwritten, no output, temporary or lock file left.
#include <catch2/catch.hpp>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "cli_sandbox.h"

namespace {

using Catch::Matchers::Contains;

struct Case {
  int line = 0;
  std::string name;
  int code = -1;
  std::string fragment;
  std::vector<std::string> args;
};

std::string Trim(const std::string& s) {
  const std::size_t a = s.find_first_not_of(" \t");
  const std::size_t b = s.find_last_not_of(" \t");
  return a == std::string::npos ? "" : s.substr(a, b - a + 1);
}

// "\x20" stands for a space inside an argument (arguments are split on spaces).
std::string Unescape(std::string s) {
  for (std::size_t at; (at = s.find("\\x20")) != std::string::npos;) s.replace(at, 4, " ");
  return s;
}

std::vector<Case> ReadCases() {
  std::ifstream in(SourcePath("tests/fixtures/cli/cases.txt"));
  std::vector<Case> out;
  std::string text;
  for (int line = 1; std::getline(in, text); ++line) {
    if (Trim(text).empty() || Trim(text)[0] == '#') continue;
    std::vector<std::string> cols;
    std::size_t pos = 0;
    for (int k = 0; k < 3; ++k) {
      const std::size_t bar = text.find('|', pos);
      cols.push_back(Trim(text.substr(pos, bar == std::string::npos ? bar : bar - pos)));
      pos = bar == std::string::npos ? text.size() : bar + 1;
    }
    Case c;
    c.line = line;
    c.name = cols[0];
    c.code = std::atoi(cols[1].c_str());
    c.fragment = cols[2];
    std::istringstream words(text.substr(pos));
    for (std::string w; words >> w;) {
      if (w.rfind("@SRC/", 0) == 0) w = SourcePath(w.substr(5));
      c.args.push_back(Unescape(w));
    }
    out.push_back(c);
  }
  return out;
}

// Every file under `dir` (relative name -> content).
std::map<std::string, std::string> Snapshot(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    const std::string name = fs::relative(e.path(), dir).string();
    files[name] = e.is_directory() ? std::string("<dir>") : ReadText(e.path());
  }
  return files;
}

bool NeedsIdent(const Case& c) {
  const std::string& cmd = c.args.empty() ? std::string() : c.args[0];
  return cmd == "identify" || cmd == "verify" || cmd == "replay";
}

}  // namespace

TEST_CASE("Every bad command line of cases.txt is refused with its message, touching nothing",
          "[cli][bad_input]") {
  const std::vector<Case> cases = ReadCases();
  // The suite's claim is "past 100 bad-input fixtures across all subcommands"
  // together with the scenario, simulation, output, sweep and identification ones.
  REQUIRE(cases.size() >= 45);
  for (const Case& c : cases) {
#ifndef SAFEQP_WITH_IDENT
    if (NeedsIdent(c)) continue;
#endif
    (void)NeedsIdent;
    INFO("cases.txt:" << c.line << ": " << c.name);
    Sandbox box;
    fs::copy(SourcePath("tests/fixtures/cli"), box.work(), fs::copy_options::recursive);
    fs::remove(box.work() / "cases.txt");
    const auto before = Snapshot(box.work());
    const Result r = box.Run(c.args);
    INFO(Show(r));
    CHECK(r.code == c.code);
    CHECK_THAT(r.err, Contains(c.fragment));
    const auto after = Snapshot(box.work());
    CHECK(after.size() == before.size());
    for (const auto& [name, content] : after) {
      INFO("file " << name);
      CHECK(before.count(name) == 1);
      if (before.count(name)) CHECK((before.at(name) == content));
    }
  }
}
