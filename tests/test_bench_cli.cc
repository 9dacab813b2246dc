// `safeqp bench` end to end, without any assertion on a timing: the JSON
// records the machine, the build and every round; --compare and --against
// report a ratio inside its interval and one of the four verdicts; bad input
// (a baseline of another suite version, a binary that is not safeqp, one that
// crashes or speaks another suite version) exits 2 with a message.
#include <sys/stat.h>
#include <yaml-cpp/yaml.h>

#include <catch2/catch.hpp>
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include "cli_sandbox.h"

namespace {

using Catch::Matchers::Contains;

const std::set<std::string> kVerdicts = {"faster", "slower", "same", "too noisy to tell"};

/// Writes an executable shell script into the sandbox.
std::string Script(const Sandbox& box, const std::string& name, const std::string& body) {
  const fs::path p = box.work() / name;
  {
    std::ofstream f(p);
    f << "#!/bin/sh\n" << body;
  }
  ::chmod(p.c_str(), 0755);
  return p.string();
}

void CheckComparison(const YAML::Node& b, std::size_t rounds) {
  CHECK(b["samples"].size() == rounds);
  const double ratio = b["ratio"].as<double>();
  const double lo = b["ratio_interval"][0].as<double>(), hi = b["ratio_interval"][1].as<double>();
  CHECK(lo <= ratio);
  CHECK(ratio <= hi);
  const std::string verdict = b["verdict"].as<std::string>();
  CHECK(kVerdicts.count(verdict) == 1);
  // Never a slower (or faster) verdict whose interval contains 1.
  if (lo <= 1 && 1 <= hi) CHECK((verdict == "same" || verdict == "too noisy to tell"));
  if (b["regression"].as<bool>()) CHECK(verdict == "slower");
}

}  // namespace

TEST_CASE("bench -o records the machine, the build and every round", "[cli][bench]") {
  Sandbox box;
  const Result r = box.Run({"bench", "--only", "qp_rprf_shape", "--only", "filter_rp20", "--rounds",
                            "6", "-o", "base.json"});
  INFO(Show(r));
  REQUIRE(r.code == 0);
  CHECK_THAT(r.out, Contains("load average") && Contains("qp_rprf_shape"));
  const YAML::Node j = YAML::LoadFile((box.work() / "base.json").string());
  CHECK(j["suite"].as<int>() >= 2);
  CHECK(j["machine"]["cores"].as<int>() >= 1);
  CHECK(!j["machine"]["cpu"].as<std::string>().empty());
  CHECK(j["machine"]["load_average_before"].size() == 3);
  CHECK(j["machine"]["load_average_after"].size() == 3);
  CHECK(!j["build"]["compiler"].as<std::string>().empty());
  CHECK(j["build"]["flags"].IsDefined());
  CHECK(!j["build"]["commit"].as<std::string>().empty());
  REQUIRE(j["benchmarks"].size() == 2);
  for (const YAML::Node& b : j["benchmarks"]) {
    CHECK(b["samples"].size() == 6);
    CHECK(b["wall_samples"].size() == 6);
    CHECK(b["clock"].as<std::string>() == "thread");
    CHECK(b["min"].as<double>() <= b["median"].as<double>());
    CHECK(b["median"].as<double>() <= b["max"].as<double>());
  }

  // The same machine and build: no note; one verdict per benchmark.
  const Result c = box.Run({"bench", "--only", "qp_rprf_shape", "--rounds", "6", "--compare",
                            "base.json", "-o", "cmp.json"});
  INFO(Show(c));
  CHECK((c.code == 0 || c.code == 1));
  CHECK_THAT(c.out, !Contains("another machine") && !Contains("another build"));
  const YAML::Node cj = YAML::LoadFile((box.work() / "cmp.json").string());
  REQUIRE(cj["benchmarks"].size() == 1);
  CheckComparison(cj["benchmarks"][0], 6);
  CHECK(cj["benchmarks"][0]["reference_median"].IsDefined());
  CHECK(c.code == (cj["regression"].as<bool>() ? 1 : 0));

  // A baseline from elsewhere is named as such.
  std::string text = ReadText(box.work() / "base.json");
  const std::string key = "\"host\": \"";
  const std::size_t at = text.find(key);
  REQUIRE(at != std::string::npos);
  text.insert(at + key.size(), "elsewhere-");
  {
    std::ofstream f(box.work() / "moved.json");
    f << text;
  }
  const Result m =
      box.Run({"bench", "--only", "qp_rprf_shape", "--rounds", "6", "--compare", "moved.json"});
  INFO(Show(m));
  CHECK_THAT(m.out, Contains("another machine") && Contains("elsewhere-"));
}

TEST_CASE("bench --against runs two binaries' rounds interleaved and pairs them", "[cli][bench]") {
  Sandbox box;
  const Result r = box.Run({"bench", "--against", SAFEQP_BINARY, "--only", "filter_rprf",
                            "--rounds", "6", "-o", "ab.json"});
  INFO(Show(r));
  REQUIRE((r.code == 0 || r.code == 1));
  CHECK_THAT(r.out, Contains("reference:") && Contains("filter_rprf"));
  const YAML::Node j = YAML::LoadFile((box.work() / "ab.json").string());
  CHECK(j["against"]["binary"].as<std::string>() == SAFEQP_BINARY);
  REQUIRE(j["benchmarks"].size() == 1);
  const YAML::Node b = j["benchmarks"][0];
  CheckComparison(b, 6);
  CHECK(b["reference_samples"].size() == 6);
  CHECK(r.code == (j["regression"].as<bool>() ? 1 : 0));
}

TEST_CASE("bench bad input exits 2: old baseline, not safeqp, crash, other suite", "[cli][bench]") {
  Sandbox box;
  // bench/baseline.json of suite 1 had no "suite" field.
  {
    std::ofstream f(box.work() / "old.json");
    f << "{\"safeqp_version\": \"0.1.0\", \"benchmarks\": [{\"name\": \"qp_rprf_shape\", "
         "\"median\": 160, \"min\": 157}]}\n";
  }
  {
    std::ofstream f(box.work() / "junk.json");
    f << "[1, 2\n";
  }
  const std::string hello =
      "echo '{\"safeqp_bench_worker\": 2, \"build\": {\"commit\": \"x\", \"flags\": \"\"}, "
      "\"benchmarks\": [\"qp_rprf_shape\"]}'\n";
  const std::string crashes = Script(box, "crashes.sh", hello + "read line\nkill -SEGV $$\n");
  const std::string garbles =
      Script(box, "garbles.sh", hello + "read line\necho '{\"ok\": true}'\nread line\necho oops\n");
  const std::string other_suite = Script(
      box, "suite1.sh", "echo '{\"safeqp_bench_worker\": 1, \"build\": {}, \"benchmarks\": []}'\n");
  const std::string silent = Script(box, "silent.sh", "exit 0\n");
  struct Case {
    std::vector<std::string> args;
    std::string message;
  };
  const std::vector<Case> cases = {
      {{"--compare", "old.json"}, "suite version 1"},
      {{"--compare", "junk.json"}, "not a safeqp bench result"},
      {{"--compare", "absent.json"}, "absent.json"},
      {{"--against", "/nonexistent/safeqp"}, "not an executable"},
      {{"--against", silent}, "not a safeqp"},
      {{"--against", other_suite}, "suite is version 1"},
      {{"--against", crashes}, "signal 11"},
      {{"--against", garbles}, "unreadable answer"},
      {{"--only", "no_such_case"}, "no such benchmark"},
      {{"--rounds=-1"}, "--rounds"},
  };
  for (const Case& c : cases) {
    std::vector<std::string> args = {"bench", "--only", "qp_rprf_shape", "--rounds", "6"};
    args.insert(args.end(), c.args.begin(), c.args.end());
    if (c.args[0] == "--only") args = {"bench", "--only", "no_such_case"};
    if (c.args[0] == "--rounds=-1") args = {"bench", "--only", "qp_rprf_shape", "--rounds=-1"};
    const Result r = box.Run(args);
    INFO(Show(r));
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Contains(c.message));
    CHECK_THAT(r.out, !Contains("REGRESSION"));
  }
}
