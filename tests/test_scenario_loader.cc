// The scenario loader (io/scenario_loader.h) against the schema of
// scenarios/README.md.
//
// Good fixtures (tests/fixtures/good/) must load with the values they spell
// out. Each bad fixture (tests/fixtures/bad/) holds one defect, named in its
// first line; its test checks the reported field path, line (and column where
// it matters) and the key part of the message, so a message that points at the
// wrong place or says the wrong thing fails. Smaller cases are inline strings.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "safeqp/io/scenario_loader.h"

namespace {

using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;
using safeqp::AlphaFamily;
using safeqp::BasisType;
using safeqp::FilterType;
using safeqp::LoadMessage;
using safeqp::LoadResult;
using safeqp::LoadScenarioFile;
using safeqp::LoadScenarioString;
using safeqp::MuFamily;

std::string FixturePath(const std::string& relative) {
  return std::string(SAFEQP_SOURCE_DIR) + "/tests/fixtures/" + relative;
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

/// Every message of `r`, one per line (shown when a check fails).
std::string AllMessages(const LoadResult& r) {
  std::string s;
  for (const LoadMessage& m : r.errors) s += m.ToString() + "\n";
  for (const LoadMessage& m : r.warnings) s += m.ToString() + "\n";
  return s.empty() ? "(no messages)" : s;
}

LoadResult LoadGood(const std::string& name) {
  LoadResult r = LoadScenarioFile(FixturePath("good/" + name + ".yaml"));
  INFO(AllMessages(r));
  REQUIRE(r.ok());
  return r;
}

LoadResult LoadBad(const std::string& name) {
  return LoadScenarioFile(FixturePath("bad/" + name + ".yaml"));
}

/// The single error of `r` (there must be exactly one).
LoadMessage OnlyError(const LoadResult& r) {
  INFO(AllMessages(r));
  REQUIRE(r.errors.size() == 1);
  return r.errors[0];
}

/// Loads bad/<name>.yaml and checks its only error: path, line and message part.
LoadMessage CheckOnlyError(const std::string& name, const std::string& path, int line,
                           const std::string& message_part) {
  const LoadResult r = LoadBad(name);
  const LoadMessage e = OnlyError(r);
  INFO(e.ToString());
  CHECK(e.path == path);
  CHECK(e.line == line);
  CHECK_THAT(e.message, Contains(message_part));
  CHECK(e.file == FixturePath("bad/" + name + ".yaml"));
  CHECK_FALSE(e.warning);
  return e;
}

/// A valid scenario as text, with `extra` lines appended at the top level.
std::string MinimalText(const std::string& safety_body, const std::string& extra = "") {
  return "name: inline\n"
         "safety:\n" +
         safety_body +
         "agents:\n"
         "  - position: [0, 0]\n"
         "    command: {type: constant, velocity: [1, -1]}\n"
         "filters:\n"
         "  - type: rp\n" +
         extra;
}

const std::string kGoodSafety = "  D: 0.6\n  D_s: 0.68\n";

// --- Good scenarios ---------------------------------------------------------

TEST_CASE("Example 2 loads with the paper's parameters", "[scenario_loader]") {
  const std::string path = FixturePath("good/example2_rp.yaml");
  const LoadResult r = LoadGood("example2_rp");
  const safeqp::Scenario& s = r.scenario;
  CHECK(r.warnings.empty());
  CHECK(s.name == "example2");
  CHECK(s.description == "RP filter, two obstacles, map of |v*_1| over p_1");
  CHECK(s.source_path == path);
  CHECK(s.text == ReadText(path));
  CHECK(s.dimension == 2);
  CHECK(s.safety.D == 0.6);
  CHECK(s.safety.D_s == 0.68);
  CHECK(s.safety.mu == MuFamily::kInverse);
  CHECK(s.safety.alpha == AlphaFamily::kLinear);
  CHECK(s.safety.alpha_c == 1.0);
  REQUIRE(s.obstacles.size() == 2);
  CHECK(s.obstacles[0].name == "upper");
  CHECK(s.obstacles[1].position == Eigen::Vector2d(-0.5, -0.5));
  REQUIRE(s.agents.size() == 1);
  CHECK(s.agents[0].name == "a1");
  CHECK(s.agents[0].position == Eigen::Vector2d(0, 0));
  CHECK(s.agents[0].command.velocity == Eigen::Vector2d(1, -1));
  REQUIRE(s.filters.size() == 1);
  CHECK(s.filters[0].type == FilterType::kRp);
  CHECK(s.filters[0].name == "rp");
  CHECK(s.filters[0].delta == 100.0);
  CHECK(s.filters[0].barrier.D_s == 0.68);
  CHECK(s.map.enabled);
  CHECK(s.map.agent == 0);
  CHECK(s.map.grid.x_min == -1.2);
  CHECK(s.map.grid.x_max == 1.2);
  CHECK(s.map.grid.nx == 241);
  CHECK(s.map.grid.ny == 241);
  CHECK_FALSE(s.map.has_feasible_point);
}

TEST_CASE("Example 3 loads the pentagon basis, c_P and the feasible-set point",
          "[scenario_loader]") {
  const LoadResult r = LoadGood("example3_rprf");
  const safeqp::Scenario& s = r.scenario;
  REQUIRE(s.filters.size() == 1);
  const safeqp::FilterParams& f = s.filters[0];
  CHECK(f.name == "rprf5");
  CHECK(f.type == FilterType::kRprf);
  CHECK(f.basis == BasisType::kPolygon);
  CHECK(f.n_p == 5);
  CHECK(f.c_K == 1.0);
  CHECK(f.c_P == 2.5);
  CHECK(s.safety.alpha_c == 1.0);
  CHECK(s.obstacles[0].name == "obstacle0");
  CHECK(s.agents[0].name == "agent0");
  CHECK(s.map.grid.nx == 121);
  CHECK(s.map.grid.y_min == -1.0);
  CHECK(s.map.grid.ny == 101);
  CHECK(s.map.has_feasible_point);
  CHECK(s.map.feasible_point[0] == -0.4);
  CHECK(s.map.feasible_point[1] == 0.4);
  CHECK(s.map.feasible_box == 2.5);
}

TEST_CASE("Omitted optional keys take the documented defaults", "[scenario_loader]") {
  const LoadResult r = LoadGood("defaults");
  const safeqp::Scenario& s = r.scenario;
  CHECK(s.description.empty());
  CHECK(s.dimension == 2);
  CHECK(s.safety.mu == MuFamily::kInverse);
  CHECK(s.safety.alpha == AlphaFamily::kLinear);
  CHECK(s.safety.alpha_c == 1.0);
  CHECK(s.obstacles.empty());
  CHECK_FALSE(s.map.enabled);
  REQUIRE(s.filters.size() == 3);
  CHECK(s.filters[0].name == "conventional");
  CHECK(s.filters[1].name == "rp");
  CHECK(s.filters[1].delta == 100.0);
  const safeqp::FilterParams& rprf = s.filters[2];
  CHECK(rprf.name == "rprf");
  CHECK(rprf.delta == 100.0);
  CHECK(rprf.basis == BasisType::kPolygon);
  CHECK(rprf.n_p == 11);
  CHECK(rprf.c_K == 1.0);
  CHECK(rprf.c_P == Approx(2.0 * std::sqrt(2.0)).epsilon(1e-15));
}

TEST_CASE("c_K = 1 with an 11-gon is a warning, not an error", "[scenario_loader]") {
  const LoadResult r = LoadGood("defaults");
  INFO(AllMessages(r));
  REQUIRE(r.warnings.size() == 1);
  const LoadMessage& w = r.warnings[0];
  CHECK(w.warning);
  CHECK(w.path == "filters[2].c_K");
  CHECK(w.line == 10);  // c_K is not written: the filter's own line.
  CHECK_THAT(w.message, Contains("below 1/c_A"));
  CHECK_THAT(w.ToString(), Contains(":10:5: warning: filters[2].c_K: "));
}

TEST_CASE("Every key of the schema is read", "[scenario_loader]") {
  const LoadResult r = LoadGood("every_key");
  const safeqp::Scenario& s = r.scenario;
  CHECK(r.warnings.empty());
  CHECK_THAT(s.description, StartsWith("Three filters side by side"));
  CHECK(s.safety.D == 0.2);
  CHECK(s.safety.mu == MuFamily::kExponential);
  CHECK(s.safety.mu_k == 5.0);
  CHECK(s.safety.alpha == AlphaFamily::kCubic);
  CHECK(s.safety.alpha_c == 0.3);
  CHECK(s.safety.alpha_c3 == 0.05);
  CHECK(s.obstacles[0].name == "post");
  REQUIRE(s.agents.size() == 3);
  CHECK(s.agents[1].command.velocity == Eigen::Vector2d(-0.5, -0.5));
  CHECK(s.agents[2].name == "agent2");
  CHECK(s.agents[2].command.velocity[1] == -0.1);
  REQUIRE(s.filters.size() == 3);
  CHECK(s.filters[0].type == FilterType::kConventional);
  CHECK(s.filters[1].delta == 50.0);
  const safeqp::FilterParams& f = s.filters[2];
  CHECK(f.delta == 200.0);
  CHECK(f.basis == BasisType::kExplicit);
  CHECK(f.n_p == 5);
  REQUIRE(f.basis_rows.rows() == 5);
  REQUIRE(f.basis_rows.cols() == 2);
  CHECK(f.basis_rows(1, 0) == -0.9510565162951535);
  CHECK(f.basis_rows(4, 1) == 0.30901699437494745);
  CHECK(f.c_A == 0.3);
  CHECK(f.c_K == 4.0);
  CHECK(f.c_P == 1.0);
  // Every filter carries the scenario's barrier.
  for (const safeqp::FilterParams& g : s.filters) CHECK(g.barrier.alpha_c3 == 0.05);
  CHECK(s.map.agent == 2);
  CHECK(s.map.grid.ny == 41);
  CHECK(s.map.feasible_box == 1.5);
}

TEST_CASE("A 3-D scenario with a Fibonacci basis loads", "[scenario_loader]") {
  const LoadResult r = LoadGood("three_d");
  const safeqp::Scenario& s = r.scenario;
  CHECK(s.dimension == 3);
  CHECK(s.safety.alpha_c == 0.75);
  CHECK(s.agents[0].position == Eigen::Vector3d(-2, 2, 0.1));
  CHECK(s.filters[1].basis == BasisType::kFibonacci);
  CHECK(s.filters[1].n_p == 50);
  CHECK(s.filters[1].c_K == 2.0);
}

TEST_CASE("The complete example of scenarios/README.md loads", "[scenario_loader]") {
  const std::string readme = ReadText(std::string(SAFEQP_SOURCE_DIR) + "/scenarios/README.md");
  const std::size_t begin = readme.find("```yaml\n");
  REQUIRE(begin != std::string::npos);
  const std::size_t end = readme.find("```", begin + 8);
  REQUIRE(end != std::string::npos);
  const LoadResult r = LoadScenarioString(readme.substr(begin + 8, end - begin - 8), "README");
  INFO(AllMessages(r));
  REQUIRE(r.ok());
  CHECK(r.scenario.filters.size() == 4);
  CHECK(r.scenario.filters[3].basis == BasisType::kExplicit);
  CHECK(r.scenario.safety.mu_k == 5.0);
}

TEST_CASE("A string loads like a file, named as given", "[scenario_loader]") {
  const std::string text = MinimalText(kGoodSafety);
  const LoadResult good = LoadScenarioString(text, "inline.yaml");
  INFO(AllMessages(good));
  CHECK(good.ok());
  CHECK(good.scenario.text == text);
  CHECK(good.scenario.source_path.empty());
  const LoadResult bad = LoadScenarioString(MinimalText("  D: 0.6\n"), "inline.yaml");
  const LoadMessage e = OnlyError(bad);
  CHECK(e.ToString() == "inline.yaml:3:3: safety.D_s: missing required key 'D_s'");
  CHECK(LoadScenarioString("[1]").errors.at(0).file == "<string>");
}

TEST_CASE("Numbers follow YAML: decimal, exponent, signs", "[scenario_loader]") {
  const LoadResult r = LoadScenarioString(MinimalText("  D: +6e-1\n  D_s: .68\n  alpha_V: 1.\n"));
  INFO(AllMessages(r));
  REQUIRE(r.ok());
  CHECK(r.scenario.safety.D == 0.6);
  CHECK(r.scenario.safety.D_s == 0.68);
  CHECK(r.scenario.safety.alpha_c == 1.0);
}

// --- One defect per bad fixture -------------------------------------------

TEST_CASE("An unknown top-level key is an error listing the allowed keys", "[scenario_loader]") {
  const LoadMessage e = CheckOnlyError("unknown_key_top", "seed", 3, "unknown key 'seed'");
  CHECK(e.column == 1);
  CHECK_THAT(e.message, Contains("allowed keys: name, description, dimension, safety, obstacles, "
                                 "agents, filters, map"));
}

TEST_CASE("An unknown nested key is an error with a suggestion", "[scenario_loader]") {
  const LoadMessage e = CheckOnlyError("unknown_key_nested", "filters[1].c_k", 18,
                                       "unknown key 'c_k' (did you mean 'c_K'?)");
  CHECK(e.column == 5);
  CHECK_THAT(e.message, Contains("allowed keys: name, type, delta, basis, c_K, c_P"));
}

TEST_CASE("A string where a number is expected is a type error", "[scenario_loader]") {
  const LoadMessage e = CheckOnlyError("wrong_type_string", "safety.D", 4,
                                       "expected a number, got a string 'zero point six'");
  CHECK(e.column == 6);
}

TEST_CASE("A mapping where a sequence is expected is a type error", "[scenario_loader]") {
  CheckOnlyError("wrong_type_mapping", "agents", 9, "expected a sequence of agents, got a mapping");
}

TEST_CASE("A quoted number is a string, not a number", "[scenario_loader]") {
  CheckOnlyError("quoted_number", "safety.D_s", 5, "expected a number, got a quoted string");
}

TEST_CASE("A missing required key is reported at its parent mapping", "[scenario_loader]") {
  const LoadMessage e =
      CheckOnlyError("missing_required", "safety.D_s", 4, "missing required key 'D_s'");
  CHECK(e.column == 3);
  CheckOnlyError("missing_command", "agents[0].command", 9, "missing required key 'command'");
}

TEST_CASE(".nan is read but is not a finite number", "[scenario_loader]") {
  CheckOnlyError("nan_value", "safety.D", 4, "must be a finite number (got .nan)");
}

TEST_CASE(".inf in a vector is reported at its entry", "[scenario_loader]") {
  const LoadMessage e = CheckOnlyError("inf_value", "agents[0].position[1]", 10,
                                       "must be a finite number (got -.inf)");
  CHECK(e.column == 19);
}

TEST_CASE("D >= D_s is an error at D_s", "[scenario_loader]") {
  CheckOnlyError("d_not_below_d_s", "safety.D_s", 5, "must be greater than D");
}

TEST_CASE("delta <= 0 is an error", "[scenario_loader]") {
  CheckOnlyError("delta_nonpositive", "filters[0].delta", 15,
                 "must be a finite number > 0 (got 0)");
}

TEST_CASE("An even n_p is an error at the n_p value", "[scenario_loader]") {
  const LoadMessage e =
      CheckOnlyError("n_p_even", "filters[1].basis.n_p", 17, "must be an odd integer >= 5 (got 4)");
  CHECK(e.ToString() == FixturePath("bad/n_p_even.yaml") +
                            ":17:33: filters[1].basis.n_p: must be an odd integer >= 5 (got 4); "
                            "an even polygon has antiparallel rows");
}

TEST_CASE("n_p below 3 is an error", "[scenario_loader]") {
  CheckOnlyError("n_p_too_small", "filters[1].basis.n_p", 17,
                 "must be an odd integer >= 5 (got 2)");
}

TEST_CASE("c_P <= 0 is an error", "[scenario_loader]") {
  CheckOnlyError("c_P_nonpositive", "filters[1].c_P", 19, "must be a finite number > 0 (got -1)");
}

TEST_CASE("Two agents at one position are an error", "[scenario_loader]") {
  const LoadMessage e = CheckOnlyError("agents_coincide", "agents[1].position", 13,
                                       "coincides with agents[0].position");
  CHECK(e.column == 15);
}

TEST_CASE("An obstacle on an agent is an error", "[scenario_loader]") {
  CheckOnlyError("agent_on_obstacle", "obstacles[0].position", 7,
                 "coincides with agents[0].position");
}

TEST_CASE("An empty file is an error", "[scenario_loader]") {
  const LoadMessage e = CheckOnlyError("empty", "", 0, "empty scenario file");
  CHECK(e.ToString() == FixturePath("bad/empty.yaml") + ": " + e.message);
}

TEST_CASE("A file of comments only is an empty file", "[scenario_loader]") {
  CheckOnlyError("comments_only", "", 0, "empty scenario file");
}

TEST_CASE("A YAML syntax error is reported at yaml-cpp's line", "[scenario_loader]") {
  // The unclosed '[' opens on line 7; yaml-cpp notices at line 8.
  CheckOnlyError("not_yaml", "", 8, "YAML syntax error: end of sequence flow not found");
  CheckOnlyError("bad_indentation", "", 5, "YAML syntax error");
}

TEST_CASE("A top level that is not a mapping is an error", "[scenario_loader]") {
  CheckOnlyError("top_level_list", "", 2, "top level must be a mapping");
  CHECK_THAT(OnlyError(LoadBad("top_level_list")).message, Contains("got a sequence"));
  CheckOnlyError("top_level_scalar", "", 2, "got a string 'just some words'");
}

TEST_CASE("A vector of the wrong length is an error", "[scenario_loader]") {
  CheckOnlyError("wrong_vector_length", "agents[0].position", 10,
                 "must have 2 entries (the scenario dimension); got 3");
}

TEST_CASE("1.5 where an integer is needed is an error", "[scenario_loader]") {
  CheckOnlyError("n_p_fraction", "filters[1].basis.n_p", 17, "must be an integer (got 1.5)");
  const LoadMessage e =
      CheckOnlyError("grid_count_fraction", "map.x[2]", 20, "must be an integer (got 240.5)");
  CHECK(e.column == 18);
}

TEST_CASE("An rprf-only key on an rp filter names the allowed type", "[scenario_loader]") {
  CheckOnlyError("rprf_key_on_rp", "filters[0].basis", 15,
                 "only for rprf filters (this filter is rp)");
}

TEST_CASE("delta on a conventional filter is an error", "[scenario_loader]") {
  CheckOnlyError("delta_on_conventional", "filters[0].delta", 15,
                 "only for rp, rprf filters (this filter is conventional)");
}

TEST_CASE("An unknown enum value lists the valid choices", "[scenario_loader]") {
  CheckOnlyError("unknown_enum", "filters[1].type", 16,
                 "unknown filter type 'rpf'; valid choices: conventional, rp, rprf");
  CheckOnlyError("mu_unknown_family", "safety.mu", 6,
                 "unknown mu family 'gaussian'; valid choices: inverse, exponential");
}

TEST_CASE("A family-specific key on another family is an error", "[scenario_loader]") {
  CheckOnlyError("cubic_key_on_linear", "safety.alpha_V.c3", 6,
                 "only for the cubic alpha_V family (this alpha_V is linear)");
}

TEST_CASE("A duplicate key is an error naming the first occurrence", "[scenario_loader]") {
  CheckOnlyError("duplicate_key", "safety.D", 5, "duplicate key 'D' (first given at line 4)");
}

TEST_CASE("Two filters with one name are an error", "[scenario_loader]") {
  CheckOnlyError("duplicate_filter_name", "filters[1].name", 15, "duplicate filter name 'rp'");
}

TEST_CASE("A second YAML document is an error", "[scenario_loader]") {
  // Reported at the '---' that starts the second document.
  CheckOnlyError("two_documents", "", 19, "holds one YAML document; found a second one");
}

TEST_CASE("A map agent index outside the agents is an error", "[scenario_loader]") {
  CheckOnlyError("map_agent_out_of_range", "map.agent", 20, "must index an agent: 0..0 (got 3)");
}

TEST_CASE("Explicit basis rows of different lengths are an error", "[scenario_loader]") {
  CheckOnlyError("explicit_ragged_rows", "filters[1].basis.rows[1]", 19,
                 "has 3 entries but rows[0] has 2");
}

TEST_CASE("All errors of a file are reported in one pass, in file order", "[scenario_loader]") {
  const LoadResult r = LoadBad("many_errors");
  INFO(AllMessages(r));
  REQUIRE(r.errors.size() == 4);
  CHECK(r.errors[0].path == "colour");
  CHECK(r.errors[0].line == 3);
  CHECK(r.errors[1].path == "safety.D");
  CHECK_THAT(r.errors[1].message, Contains("> 0 (got -1)"));
  CHECK(r.errors[2].path == "agents[0].position[1]");
  CHECK_THAT(r.errors[2].message, Contains("expected a number, got a string 'x'"));
  CHECK(r.errors[3].path == "filters[1].basis.n_p");
  CHECK(r.errors[3].line == 18);
}

TEST_CASE("A missing file is an error naming the path and the OS reason", "[scenario_loader]") {
  const std::string path = FixturePath("bad/no_such_file.yaml");
  const LoadResult r = LoadScenarioFile(path);
  const LoadMessage e = OnlyError(r);
  CHECK(e.file == path);
  CHECK(e.line == 0);
  CHECK(e.ToString() == path + ": cannot open scenario file: No such file or directory");
  const LoadMessage dir = OnlyError(LoadScenarioFile(FixturePath("bad")));
  CHECK_THAT(dir.message, Contains("is a directory, not a scenario file"));
}

// --- Inline edge cases ----------------------------------------------------

TEST_CASE("Malformed numbers are errors that say what was found", "[scenario_loader]") {
  struct Case {
    std::string d_line;
    std::string message_part;
  };
  const std::vector<Case> cases = {
      {"  D: 1e999\n", "must be a finite number (got 1e999, outside the range of a double)"},
      {"  D: +.inf\n", "must be a finite number (got +.inf)"},
      {"  D: .NaN\n", "must be a finite number (got .NaN)"},
      {"  D: 0x10\n", "expected a number, got a string '0x10'"},
      {"  D: 1,5\n", "expected a number, got a string '1,5'"},
      {"  D: true\n", "expected a number, got a string 'true'"},
      {"  D: !!str 0.6\n", "expected a number, got a string '0.6'"},
      {"  D: [0.6]\n", "expected a number, got a sequence"},
      {"  D: {value: 0.6}\n", "expected a number, got a mapping"},
      {"  D:\n", "expected a number, got an empty value"},
  };
  for (const Case& c : cases) {
    const LoadResult r = LoadScenarioString(MinimalText(c.d_line + "  D_s: 0.68\n"));
    INFO(c.d_line);
    const LoadMessage e = OnlyError(r);
    CHECK(e.path == "safety.D");
    CHECK(e.line == 3);
    CHECK_THAT(e.message, Contains(c.message_part));
  }
}

TEST_CASE("Integer fields reject fractions, overflow and out-of-set values", "[scenario_loader]") {
  struct Case {
    std::string dimension;
    std::string message_part;
  };
  const std::vector<Case> cases = {
      {"2.0", "must be an integer (got 2.0)"},
      {"99999999999", "integer out of range (got 99999999999)"},
      {"two", "expected an integer, got a string 'two'"},
      {"4", "must be 2 or 3 (got 4)"},
  };
  for (const Case& c : cases) {
    const LoadResult r =
        LoadScenarioString("dimension: " + c.dimension + "\n" + MinimalText(kGoodSafety));
    INFO(c.dimension);
    const LoadMessage e = OnlyError(r);
    CHECK(e.path == "dimension");
    CHECK(e.line == 1);
    CHECK(e.column == 12);
    CHECK_THAT(e.message, Contains(c.message_part));
  }
}

TEST_CASE("A schema error hides the semantic errors that follow from it", "[scenario_loader]") {
  // D is unreadable, so "D_s must be greater than D" would be noise.
  const LoadMessage e = OnlyError(LoadScenarioString(MinimalText("  D: abc\n  D_s: 0.1\n")));
  CHECK(e.path == "safety.D");
  // A filter of unknown type is not checked further.
  const LoadResult r =
      LoadScenarioString(MinimalText(kGoodSafety, "  - type: magic\n    delta: -1\n    c_K: 0\n"));
  CHECK(OnlyError(r).path == "filters[1].type");
}

TEST_CASE("A semantic error on an unwritten field points at the nearest written parent",
          "[scenario_loader]") {
  // rprf defaults to a polygon basis, which is 2-D only.
  const LoadResult r = LoadScenarioString(
      "name: x\ndimension: 3\nsafety: {D: 0.6, D_s: 0.68}\nagents:\n"
      "  - position: [0, 0, 0]\n    command: {type: constant, velocity: [1, 0, 0]}\n"
      "filters:\n  - name: f\n    type: rprf\n");
  const LoadMessage e = OnlyError(r);
  CHECK(e.path == "filters[0].basis.type");
  CHECK(e.line == 8);
  CHECK_THAT(e.message, Contains("polygon is a 2-D basis"));
}

TEST_CASE("Binary data is refused with the offending byte", "[scenario_loader]") {
  const std::string elf(
      "\x7f"
      "ELF\x02\x01\x01\x00\x00\x00",
      10);
  const LoadMessage e = OnlyError(LoadScenarioString(elf, "a.out"));
  CHECK(e.line == 1);
  CHECK(e.column == 1);
  CHECK_THAT(e.message, Contains("not a YAML text file: byte 0x7f"));
  const LoadMessage utf = OnlyError(LoadScenarioString("name: ok\nbad: \xff\xfe\n"));
  CHECK(utf.line == 2);
  CHECK(utf.column == 6);
  // Valid UTF-8 is text.
  const LoadResult r =
      LoadScenarioString("name: \xc3\xa9t\xc3\xa9\n" + MinimalText(kGoodSafety).substr(13));
  INFO(AllMessages(r));
  CHECK(r.ok());
  CHECK(r.scenario.name == "\xc3\xa9t\xc3\xa9");
}

TEST_CASE("Aliases, even cyclic ones, cannot make the loader loop", "[scenario_loader]") {
  const LoadResult r =
      LoadScenarioString(MinimalText(kGoodSafety, "obstacles:\n  - position: &p [*p, 1]\n"));
  const LoadMessage e = OnlyError(r);
  CHECK(e.path == "obstacles[0].position[0]");
  CHECK_THAT(e.message, Contains("expected a number, got a sequence"));
}

TEST_CASE("A stray comma at block level is a syntax error, not a hang", "[scenario_loader]") {
  // yaml-cpp 0.7's LoadAll never returns on this input (jbeder/yaml-cpp#1040).
  const LoadMessage e = OnlyError(LoadScenarioString("# first line\n,\nname: x\n"));
  CHECK(e.line == 2);
  CHECK(e.message == "YAML syntax error: unexpected ','");
}

TEST_CASE("Deep nesting is a syntax error, not a stack overflow", "[scenario_loader]") {
  const std::string deep = "name: " + std::string(20000, '[') + std::string(20000, ']') + "\n";
  const LoadResult r = LoadScenarioString(deep);
  REQUIRE_FALSE(r.ok());
  CHECK_THAT(r.errors[0].message, StartsWith("YAML syntax error"));
}

TEST_CASE("Random corruptions of a good file never throw", "[scenario_loader]") {
  const std::string good = ReadText(FixturePath("good/every_key.yaml"));
  REQUIRE_FALSE(good.empty());
  std::mt19937_64 rng(20240601);
  const std::string alphabet = "[]{}:,-#&*!|>'\"\n \t.0123456789e+abcxyz";
  for (int trial = 0; trial < 300; ++trial) {
    std::string text = good;
    const int edits = 1 + static_cast<int>(rng() % 4);
    for (int k = 0; k < edits; ++k) {
      const std::size_t at = rng() % text.size();
      switch (rng() % 3) {
        case 0:
          text[at] = alphabet[rng() % alphabet.size()];
          break;
        case 1:
          text.erase(at, 1 + rng() % 8);
          break;
        default:
          text.insert(at, 1, alphabet[rng() % alphabet.size()]);
          break;
      }
    }
    LoadResult r;
    REQUIRE_NOTHROW(r = LoadScenarioString(text, "fuzz"));
    for (const LoadMessage& m : r.errors) {
      INFO(text);
      CHECK_FALSE(m.message.empty());
    }
  }
}

}  // namespace
