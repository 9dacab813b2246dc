// The `safeqp` executable (apps/): exit codes (0 ok, 1 run failed, 2 bad
// input), what it prints, and the files it leaves behind. Each case runs the
// built binary (SAFEQP_BINARY) through the shell in a fresh temporary working
// directory; stdout and stderr are captured to files outside it, so that the
// directory listing shows exactly what the command wrote.
#include <hdf5.h>
#include <sys/wait.h>

#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "cli_sandbox.h"
#include "safeqp/core/version.h"
#include "safeqp/io/json.h"

namespace {

using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;

/// The JSON object of run `name` in `run --json` output (up to the next run).
std::string RunObject(const std::string& json, const std::string& name) {
  const std::string key = "{\"name\":\"" + name + "\"";
  const std::size_t begin = json.find(key);
  if (begin == std::string::npos) return "";
  const std::size_t end = json.find("{\"name\":", begin + key.size());
  return json.substr(begin, end == std::string::npos ? std::string::npos : end - begin);
}

/// Dimensions of dataset `name` in HDF5 file `path` (empty when it cannot be read).
std::vector<hsize_t> DatasetShape(const fs::path& path, const std::string& name) {
  std::vector<hsize_t> dims;
  H5E_BEGIN_TRY {
    const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    if (file >= 0) {
      const hid_t set = H5Dopen2(file, name.c_str(), H5P_DEFAULT);
      if (set >= 0) {
        const hid_t space = H5Dget_space(set);
        const int rank = H5Sget_simple_extent_ndims(space);
        if (rank >= 0) {
          dims.resize(static_cast<std::size_t>(rank));
          H5Sget_simple_extent_dims(space, dims.data(), nullptr);
        }
        H5Sclose(space);
        H5Dclose(set);
      }
      H5Fclose(file);
    }
  }
  H5E_END_TRY;
  return dims;
}

/// True when HDF5 file `path` has attribute `name` on its root group.
bool HasRootAttribute(const fs::path& path, const std::string& name) {
  bool found = false;
  H5E_BEGIN_TRY {
    const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    if (file >= 0) {
      found = H5Aexists_by_name(file, "/", name.c_str(), H5P_DEFAULT) > 0;
      H5Fclose(file);
    }
  }
  H5E_END_TRY;
  return found;
}

const std::string kExample1 = SourcePath("scenarios/paper/example1.yaml");
const std::string kExample2 = SourcePath("scenarios/paper/example2.yaml");
const std::string kSec6b = SourcePath("scenarios/paper/sec6b.yaml");
const std::string kSec6c = SourcePath("scenarios/paper/sec6c.yaml");
/// One defect: simulation.dt = 0 at line 15, column 7.
const std::string kBad = SourcePath("tests/fixtures/bad_sim/dt_zero.yaml");

// --- Version, help, command-line errors -------------------------------------------

TEST_CASE("safeqp --version prints the version and exits 0", "[cli]") {
  Sandbox box;
  const Result r = box.Run({"--version"});
  INFO(Show(r));
  CHECK(r.code == 0);
  CHECK(r.out == std::string("safeqp ") + safeqp::kVersion + "\n");
}

TEST_CASE("safeqp --help and every subcommand's --help exit 0", "[cli]") {
  Sandbox box;
  const Result top = box.Run({"--help"});
  INFO(Show(top));
  REQUIRE(top.code == 0);
  CHECK_THAT(top.out, Contains("Usage") && Contains("Subcommands"));
  // Every subcommand listed by --help (at least qp, map and run).
  std::set<std::string> commands;
  const std::size_t list = top.out.find("Subcommands:");
  REQUIRE(list != std::string::npos);
  std::istringstream lines(top.out.substr(list));
  std::string line;
  std::getline(lines, line);
  const std::regex entry("^  ([a-z_-]+)\\s.*");
  std::smatch m;
  while (std::getline(lines, line) && std::regex_match(line, m, entry)) commands.insert(m[1]);
  for (const char* c : {"qp", "map", "run"}) CHECK(commands.count(c) == 1);
  for (const std::string& c : commands) {
    const Result r = box.Run({c, "--help"});
    INFO(c << "\n" << Show(r));
    CHECK(r.code == 0);
    CHECK_THAT(r.out, Contains("Usage") && Contains(c));
  }
  CHECK(box.Files().empty());
}

TEST_CASE("Command-line errors exit 2 with a message", "[cli]") {
  Sandbox box;
  const std::vector<std::vector<std::string>> cases = {
      {},                                                 // no subcommand
      {"frobnicate"},                                     // unknown subcommand
      {"--bogus"},                                        // unknown option
      {"qp", "--bogus", kExample1},                       // unknown subcommand option
      {"qp"},                                             // missing scenario
      {"run", kSec6b},                                    // missing -o
      {"map", kExample2, "-o", "X.h5", "--grid", "ten"},  // option value of the wrong type
      {"map", kExample2, "-o", "X.h5", "--grid", "1"},    // option value out of range
      {"qp", kExample1, "extra"},                         // extra positional
  };
  for (const auto& args : cases) {
    const Result r = box.Run(args);
    std::string joined;
    for (const std::string& a : args) joined += a + " ";
    INFO(joined << "\n" << Show(r));
    CHECK(r.code == 2);
    CHECK_FALSE(r.err.empty());
  }
  CHECK(box.Files().empty());
}

// --- qp -------------------------------------------------------------------------

TEST_CASE("qp reports Example 1 infeasible and names both obstacles", "[cli]") {
  Sandbox box;
  const Result r = box.Run({"qp", kExample1});
  INFO(Show(r));
  CHECK(r.code == 0);
  CHECK_THAT(r.out, Contains("infeasible") && Contains("obstacle p2") && Contains("obstacle p3"));
  CHECK(r.err.empty());

  const Result j = box.Run({"qp", "--json", kExample1});
  INFO(Show(j));
  CHECK(j.code == 0);
  CHECK_THAT(j.out, StartsWith("{") && Contains("\"status\":\"infeasible\"") &&
                        Contains("\"obstacle p2\"") && Contains("\"obstacle p3\""));
  CHECK(box.Files().empty());
}

TEST_CASE("qp evaluates tracking and goto_goal commands at t = 0", "[cli]") {
  // v^c of a tracking command is -k (p - p^r(0)) + dp^r/dt(0), not a stored velocity.
  Sandbox box;
  const Result r = box.Run({"qp", "--json", kSec6c});
  INFO(Show(r));
  CHECK(r.code == 0);
  CHECK_THAT(r.out, Contains("\"agent\":\"q3\""));
  const Result g = box.Run({"qp", SourcePath("tests/fixtures/good_sim/every_sim_key.yaml")});
  INFO(Show(g));
  CHECK(g.code == 0);
  CHECK_THAT(g.out, Contains("agent sat at [3, 0]"));
}

// --- map ------------------------------------------------------------------------

TEST_CASE("map writes the HDF5 map and leaves no temporary file", "[cli]") {
  Sandbox box;
  const Result r = box.Run({"map", kExample2, "-o", "X.h5", "--grid", "61", "--json"});
  INFO(Show(r));
  CHECK(r.code == 0);
  CHECK_THAT(r.out, Contains("\"name\":\"rp\"") && Contains("\"spacing\":0.05"));
  CHECK(box.Files() == std::set<std::string>{"X.h5"});
  CHECK(DatasetShape(box.work() / "X.h5", "/rp/speed") == std::vector<hsize_t>{61, 61});
  CHECK(DatasetShape(box.work() / "X.h5", "/rp/v_star") == std::vector<hsize_t>{61, 61, 2});
  CHECK(HasRootAttribute(box.work() / "X.h5", "scenario"));
}

TEST_CASE("map of a scenario without a map section is bad input", "[cli]") {
  Sandbox box;
  const Result r = box.Run({"map", kExample1, "-o", "X.h5"});
  INFO(Show(r));
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("map"));
  CHECK(box.Files().empty());
}

TEST_CASE("qp and map apply --set overrides as an edited scenario file does", "[cli]") {
  Sandbox box;
  // Example 2 with three fields changed in the text, against --set on the original.
  std::string text = ReadText(kExample2);
  const std::vector<std::pair<std::string, std::string>> edits = {
      {"position: [0.0, 0.0]", "position: [0.25, -0.75]"},
      {"delta: 100", "delta: 50"},
      {"c: 1.0", "c: 2.0"}};
  for (const auto& [from, to] : edits) {
    const std::size_t at = text.find(from);
    REQUIRE(at != std::string::npos);
    text.replace(at, from.size(), to);
  }
  const fs::path edited = box.work() / "edited.yaml";
  std::ofstream(edited) << text;
  const std::vector<std::string> sets = {"--set", "agents[0].position=[0.25, -0.75]",
                                         "--set", "filters[0].delta=50",
                                         "--set", "safety.alpha_V.c=2.0"};
  auto with_sets = [&](std::vector<std::string> args) {
    args.insert(args.end(), sets.begin(), sets.end());
    return args;
  };
  const Result q_edit = box.Run({"qp", edited.string(), "--json"});
  const Result q_set = box.Run(with_sets({"qp", kExample2, "--json"}));
  const Result q_orig = box.Run({"qp", kExample2, "--json"});
  INFO(Show(q_edit) << Show(q_set));
  CHECK(q_edit.code == 0);
  CHECK(q_set.code == 0);
  CHECK(q_set.out == q_edit.out);
  CHECK(q_orig.out != q_edit.out);
  const Result m_edit = box.Run({"map", edited.string(), "-o", "M.h5", "--grid", "21", "--json"});
  const Result m_set =
      box.Run(with_sets({"map", kExample2, "-o", "M.h5", "--grid", "21", "--json"}));
  const Result m_orig = box.Run({"map", kExample2, "-o", "M.h5", "--grid", "21", "--json"});
  INFO(Show(m_edit) << Show(m_set));
  CHECK(m_edit.code == 0);
  CHECK(m_set.code == 0);
  CHECK(m_set.out == m_edit.out);
  CHECK(m_orig.out != m_edit.out);
  // A bad value is reported against the --set argument, exit 2.
  const std::vector<std::vector<std::string>> bad = {
      {"qp", kExample2, "--set", "filters[0].delta=-1"},
      {"map", kExample2, "-o", "B.h5", "--set", "filters[0].delta=-1"}};
  for (const std::vector<std::string>& args : bad) {
    const Result b = box.Run(args);
    INFO(Show(b));
    CHECK(b.code == 2);
    CHECK_THAT(b.err, Contains("--set filters[0].delta=-1") && Contains("delta"));
  }
  CHECK_FALSE(fs::exists(box.work() / "B.h5"));
}

// --- run ------------------------------------------------------------------------

TEST_CASE("run of Sec. VI-B: RP collides, RPRF does not", "[cli]") {
  Sandbox box;
  const Result r = box.Run({"run", kSec6b, "-o", "T.h5", "--json"});
  INFO(Show(r));
  CHECK(r.code == 0);
  const std::string rp = RunObject(r.out, "rp"), rprf = RunObject(r.out, "rprf");
  INFO("rp: " << rp << "\nrprf: " << rprf);
  CHECK_THAT(rp, Contains("\"status\":\"completed\"") && Contains("\"collision\":true"));
  CHECK_THAT(rprf, Contains("\"status\":\"completed\"") && Contains("\"collision\":false"));
  CHECK(box.Files() == std::set<std::string>{"T.h5"});
  // 12 s at dt = 1 ms, one agent in the plane.
  const std::vector<hsize_t> p = DatasetShape(box.work() / "T.h5", "/rprf/p");
  REQUIRE(p.size() == 3);
  CHECK(p[0] >= 12000);
  CHECK(p[1] == 1);
  CHECK(p[2] == 2);
  CHECK(DatasetShape(box.work() / "T.h5", "/rp/p") == p);
  CHECK(HasRootAttribute(box.work() / "T.h5", "scenario"));
}

TEST_CASE("run applies --set overrides, before or after the scenario", "[cli]") {
  Sandbox box;
  const Result r = box.Run({"run", "--set", "simulation.duration=0.5", "--set",
                            "simulation.dt=0.0005", kSec6b, "-o", "T.h5", "--json"});
  INFO(Show(r));
  CHECK(r.code == 0);
  CHECK_THAT(RunObject(r.out, "rp"), Contains("\"dt\":0.0005") && Contains("\"steps\":1000"));
  const Result f = box.Run({"run", kSec6b, "-o", "U.h5", "--filter", "rprf", "--set",
                            "simulation.duration=0.2", "--json"});
  INFO(Show(f));
  CHECK(f.code == 0);
  CHECK(RunObject(f.out, "rp").empty());
  CHECK_THAT(RunObject(f.out, "rprf"), Contains("\"end_time\":0.2"));
  CHECK(box.Files() == std::set<std::string>{"T.h5", "U.h5"});
}

// --- Bad input and failed output ---------------------------------------------------

TEST_CASE("A bad scenario exits 2 with file:line:col: path: message and writes nothing", "[cli]") {
  Sandbox box;
  const std::vector<std::vector<std::string>> cases = {
      {"qp", kBad}, {"run", kBad, "-o", "T.h5"}, {"run", kBad, "-o", "T.h5", "--json"}};
  for (const auto& args : cases) {
    const Result r = box.Run(args);
    INFO(args[0] << "\n" << Show(r));
    CHECK(r.code == 2);
    CHECK_THAT(r.err, StartsWith(kBad + ":15:7: simulation.dt: must be a finite number > 0"));
    CHECK(r.out.empty());
  }
  // map checks the file before it looks for a map section.
  const Result m = box.Run({"map", SourcePath("tests/fixtures/bad/n_p_even.yaml"), "-o", "X.h5"});
  INFO(Show(m));
  CHECK(m.code == 2);
  CHECK(std::regex_search(m.err, std::regex("n_p_even\\.yaml:[0-9]+:[0-9]+: filters\\[[0-9]+\\]"
                                            "\\.basis\\.n_p: ")));
  CHECK(box.Files().empty());
}

TEST_CASE("A missing scenario file exits 2 naming the file", "[cli]") {
  Sandbox box;
  const Result r = box.Run({"run", "no_such.yaml", "-o", "T.h5"});
  INFO(Show(r));
  CHECK(r.code == 2);
  CHECK_THAT(r.err, StartsWith("no_such.yaml: cannot open scenario file"));
  CHECK(box.Files().empty());
}

TEST_CASE("run --set simulation.dt=-1 exits 2, reported against the --set", "[cli]") {
  Sandbox box;
  const Result r = box.Run({"run", kSec6b, "-o", "T.h5", "--set", "simulation.dt=-1"});
  INFO(Show(r));
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("--set simulation.dt=-1: simulation.dt: must be a finite number > 0"));
  const Result bad = box.Run({"run", kSec6b, "-o", "T.h5", "--set", "nosuchkey=1"});
  INFO(Show(bad));
  CHECK(bad.code == 2);
  CHECK_THAT(bad.err, Contains("--set nosuchkey=1: nosuchkey: unknown key"));
  CHECK(box.Files().empty());
}

TEST_CASE("An unwritable output path exits 2 before any work, with a clear message", "[cli]") {
  Sandbox box;
  const std::string target = "/nonexistent/dir/x.h5";
  const Result run = box.Run({"run", kSec6b, "-o", target, "--set", "simulation.duration=0.1"});
  INFO(Show(run));
  CHECK(run.code == 2);
  CHECK_THAT(run.err, Contains(target) && Contains("directory /nonexistent/dir does not exist") &&
                          Contains("No such file or directory"));
  const Result map = box.Run({"map", kExample2, "-o", target, "--grid", "11"});
  INFO(Show(map));
  CHECK(map.code == 2);
  CHECK_THAT(map.err, Contains(target) && Contains("No such file or directory"));
  // An existing directory where the file should go.
  fs::create_directory(box.work() / "taken.h5");
  const Result dir = box.Run({"map", kExample2, "-o", "taken.h5", "--grid", "11"});
  INFO(Show(dir));
  CHECK(dir.code == 2);
  CHECK_THAT(dir.err, Contains("-o taken.h5: is a directory"));
  CHECK(box.Files() == std::set<std::string>{"taken.h5"});
  CHECK(fs::is_empty(box.work() / "taken.h5"));
}

}  // namespace

TEST_CASE("reproduce: every claim of the paper holds and every result file is written",
          "[cli][slow]") {
  Sandbox box;
  const Result r = box.Run({"reproduce", "-o", "results", "--no-plots"});
  INFO(Show(r));
  REQUIRE(r.code == 0);
  const std::string summary = ReadText(box.work() / "results" / "summary.md");
  REQUIRE_THAT(summary, Contains("## Claims"));
  CHECK_THAT(summary, !Contains("**NO**"));
  // One table row per claim: the paper's (Examples 1-3, Sec. VI-B, VI-C, the
  // start-position sweep) and, with the identification module, Sec. VI-A's.
  const std::string claims = summary.substr(summary.find("## Claims"));
  long rows = 0;
  for (std::size_t at = claims.find("\n| "); at != std::string::npos;
       at = claims.find("\n| ", at + 1))
    ++rows;
  rows -= 1;  // Header row.
#ifdef SAFEQP_WITH_IDENT
  CHECK(rows == 16);
#else
  CHECK(rows == 11);
#endif
  for (const char* f : {"example1.json", "example2.h5", "example3.h5", "sec6b.h5", "sec6c.h5",
                        "sec6b_start_small.h5"}) {
    CHECK(fs::exists(box.work() / "results" / f));
  }
  // claims.json: the same claims, each with its section, verdict and thresholds.
  std::string error;
  const std::optional<safeqp::Json> j =
      safeqp::ParseJson(ReadText(box.work() / "results" / "claims.json"), &error);
  INFO(error);
  REQUIRE(j.has_value());
  CHECK((*j)["all_hold"] == true);
  REQUIRE((*j)["claims"].size() == static_cast<std::size_t>(rows));
  for (const safeqp::Json& c : (*j)["claims"]) {
    CHECK(c["verdict"] == "pass");
    CHECK(c["missing"] == false);
    // The summary's row: the same texts with '|' escaped for markdown.
    auto cell = [](std::string text) {
      for (std::size_t at = text.find('|'); at != std::string::npos; at = text.find('|', at + 2))
        text.replace(at, 1, "\\|");
      return text;
    };
    CHECK_THAT(summary, Contains("| " + cell(c["what"].get<std::string>()) + " | " +
                                 cell(c["evidence"].get<std::string>()) + " | yes |"));
    CHECK_FALSE(c["section"].get<std::string>().empty());
    REQUIRE(c["thresholds"].is_array());
    for (const safeqp::Json& t : c["thresholds"]) {
      CHECK(t.contains("name"));
      CHECK(t.contains("value"));
      CHECK(t.contains("unit"));
    }
  }
#ifdef SAFEQP_WITH_IDENT
  // The real flight is replayed with every model, as a measurement (no claim).
  CHECK_THAT(summary, Contains("## Sec. VI-C: the real flight replayed"));
  CHECK_THAT(summary, Contains("| rprf | crazyflie_identified_diagonal |"));
  CHECK(fs::exists(box.work() / "results" / "sec6c_flight_replay.h5"));
  CHECK(fs::exists(box.work() / "results" / "sec6c_flight_replay.json"));
  // The identified model files load into a scenario as they are.
  for (const char* stem : {"crazyflie_identified", "crazyflie_identified_diagonal"}) {
    const fs::path model = box.work() / "results" / (std::string(stem) + ".yaml");
    REQUIRE(fs::exists(model));
    const Result run = box.Run({"run", SourcePath("scenarios/paper/sec6b.yaml"), "-o",
                                std::string(stem) + ".h5", "--set", "simulation.duration=1",
                                "--set", "agents[0].actuation.model=" + model.string()});
    INFO(Show(run));
    CHECK(run.code == 0);
  }
#endif
}
