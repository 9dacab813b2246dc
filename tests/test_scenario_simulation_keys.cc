// The simulation keys of the scenario loader (io/scenario_loader.h): the
// `simulation` section, per-agent `actuation` (inline or from a model file) and
// `initial_velocity`, the tracking and goto_goal commands, and `--set`
// overrides, against the schema of scenarios/README.md.
//
// Each bad fixture (tests/fixtures/bad_sim/) holds one defect, named in its
// first line; its test checks the file, line, column, field path and the key
// words of the message. Good fixtures (tests/fixtures/good_sim/) and the
// curated scenarios (scenarios/paper/, scenarios/more/) must load without
// errors, with the values they spell out.
#include <unistd.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "safeqp/core/actuation.h"
#include "safeqp/io/scenario_loader.h"

namespace {

using Catch::Matchers::Contains;
using Catch::Matchers::EndsWith;
using Catch::Matchers::StartsWith;
using safeqp::ActuationSpec;
using safeqp::CommandSpec;
using safeqp::LoadMessage;
using safeqp::LoadResult;
using safeqp::LoadScenarioFile;
using safeqp::Scenario;

std::string SourcePath(const std::string& relative) {
  return std::string(SAFEQP_SOURCE_DIR) + "/" + relative;
}

std::string BadSim(const std::string& name) { return SourcePath("tests/fixtures/bad_sim/" + name); }

std::string GoodSim(const std::string& name) {
  return SourcePath("tests/fixtures/good_sim/" + name);
}

std::string AllMessages(const LoadResult& r) {
  std::string s;
  for (const LoadMessage& m : r.errors) s += m.ToString() + "\n";
  for (const LoadMessage& m : r.warnings) s += m.ToString() + "\n";
  return s.empty() ? "(no messages)" : s;
}

/// Loads `path` (with overrides) and requires that it has no errors.
LoadResult LoadOk(const std::string& path, const std::vector<std::string>& sets = {}) {
  LoadResult r = LoadScenarioFile(path, sets);
  INFO(path << "\n" << AllMessages(r));
  REQUIRE(r.ok());
  return r;
}

LoadMessage OnlyError(const LoadResult& r) {
  INFO(AllMessages(r));
  REQUIRE(r.errors.size() == 1);
  return r.errors[0];
}

/// Loads bad_sim/<name>.yaml and checks its only error. `file` is the file the
/// error must name ("" for the fixture itself). `column` 0 skips the column.
LoadMessage CheckOnlyError(const std::string& name, const std::string& path, int line, int column,
                           const std::vector<std::string>& words, const std::string& file = "") {
  const LoadResult r = LoadScenarioFile(BadSim(name + ".yaml"));
  const LoadMessage e = OnlyError(r);
  INFO(e.ToString());
  CHECK(e.file == (file.empty() ? BadSim(name + ".yaml") : file));
  CHECK(e.line == line);
  if (column > 0) CHECK(e.column == column);
  CHECK(e.path == path);
  for (const std::string& w : words) CHECK_THAT(e.message, Contains(w));
  CHECK_FALSE(e.warning);
  CHECK(r.warnings.empty());
  return e;
}

/// The only error of loading `path` with `sets`.
LoadMessage OnlySetError(const std::string& path, const std::vector<std::string>& sets) {
  const LoadResult r = LoadScenarioFile(path, sets);
  return OnlyError(r);
}

const std::string kSec6b = "scenarios/paper/sec6b.yaml";
const std::string kSec6c = "scenarios/paper/sec6c.yaml";
const std::string kExample1 = "scenarios/paper/example1.yaml";

// --- Actuation defects --------------------------------------------------------

TEST_CASE("A non-Hurwitz A is an error naming the unstable eigenvalue", "[loader]") {
  CheckOnlyError("non_hurwitz", "agents[0].actuation.A", 14, 10,
                 {"not Hurwitz", "eigenvalue 0.12+0i", "real part >= 0"});
}

TEST_CASE("A B of the wrong shape is an error giving both shapes", "[loader]") {
  CheckOnlyError("b_wrong_shape", "agents[0].actuation.B", 15, 10,
                 {"must be 2x2", "states x position dimension", "got 3x2"});
}

TEST_CASE("A C of the wrong shape is an error giving both shapes", "[loader]") {
  CheckOnlyError("c_wrong_shape", "agents[0].actuation.C", 16, 10,
                 {"must be 2x2", "position dimension x states", "got 2x3"});
}

TEST_CASE("NaN in a model file is reported in the model file, at its line", "[loader]") {
  CheckOnlyError("model_nan", "A[1][0]", 5, 6, {"must be a finite number", ".nan"},
                 BadSim("nan.model.yaml"));
}

TEST_CASE("A missing model file is an error naming the resolved path", "[loader]") {
  const LoadMessage e = CheckOnlyError("model_missing", "agents[0].actuation.model", 14, 14,
                                       {"cannot open model file", "No such file or directory"});
  // Resolved relative to the scenario file, not the working directory.
  CHECK_THAT(e.message, Contains(BadSim("models/no_such_model.yaml")));
}

TEST_CASE("A model file that is not YAML is a syntax error in the model file", "[loader]") {
  CheckOnlyError("model_not_yaml", "", 3, 0, {"YAML syntax error"}, BadSim("not_yaml.model.yaml"));
}

TEST_CASE("A binary model file is refused with the offending byte", "[loader]") {
  // A model file with a NUL byte, written here and named by an (absolute) --set.
  const std::string dir =
      std::filesystem::temp_directory_path() / ("safeqp_loader_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  {
    std::FILE* f = std::fopen((dir + "/bin.model.yaml").c_str(), "wb");
    REQUIRE(f != nullptr);
    const char bytes[] = {'A', ':', ' ', '\0', '\x01', '\n'};
    std::fwrite(bytes, 1, sizeof bytes, f);
    std::fclose(f);
  }
  const LoadMessage e =
      OnlySetError(SourcePath(kSec6b), {"agents[0].actuation.model=" + dir + "/bin.model.yaml"});
  CHECK(e.file == dir + "/bin.model.yaml");
  CHECK(e.line == 1);
  CHECK(e.column == 4);
  CHECK_THAT(e.message, Contains("not a YAML text file") && Contains("0x00"));
  std::filesystem::remove_all(dir);
}

TEST_CASE("A model file and an inline A together are an error", "[loader]") {
  CheckOnlyError("model_and_inline", "agents[0].actuation.model", 14, 7,
                 {"either a model file or inline A, B, C, not both"});
}

TEST_CASE("An unknown actuation type lists the valid choices", "[loader]") {
  CheckOnlyError("unknown_actuation_type", "agents[0].actuation.type", 13, 13,
                 {"unknown actuation type 'quadratic'",
                  "valid choices: ideal, linear, first_order, saturated_lag"});
}

TEST_CASE("tau on a linear actuation is an error naming the types it is for", "[loader]") {
  CheckOnlyError("tau_on_linear", "agents[0].actuation.tau", 15, 7,
                 {"only for first_order, saturated_lag actuation", "this actuation is linear"});
}

TEST_CASE("A DC gain that fails Assumption 1 is an error giving the residual", "[loader]") {
  CheckOnlyError("dc_gain", "agents[0].actuation.C", 16, 10,
                 {"fails Assumption 1", "|I + C A^-1 B| = 0.5", "dc_gain_tolerance 0.005"});
}

TEST_CASE("allow_unverified turns the DC-gain failure into a warning", "[loader]") {
  const LoadResult r = LoadOk(BadSim("dc_gain_allowed.yaml"));
  REQUIRE(r.warnings.size() == 1);
  const LoadMessage& w = r.warnings[0];
  INFO(w.ToString());
  CHECK(w.warning);
  CHECK(w.file == BadSim("dc_gain_allowed.yaml"));
  CHECK(w.line == 16);
  CHECK(w.path == "agents[0].actuation.C");
  CHECK_THAT(w.message, Contains("fails Assumption 1") && Contains("allow_unverified"));
  CHECK_THAT(w.ToString(), Contains(":16:10: warning: agents[0].actuation.C: "));
  CHECK(r.scenario.agents[0].actuation.allow_unverified);
}

TEST_CASE("dc_gain_tolerance decides the DC-gain check, also for a model file", "[loader]") {
  // The Crazyflie model's residual is 9.9e-4: inside 5e-3 (default), outside 1e-4.
  const std::string path = SourcePath(kSec6b);
  const LoadResult ok = LoadOk(path);
  for (const LoadMessage& w : ok.warnings) CHECK_THAT(w.path, !StartsWith("agents"));
  const LoadMessage e = OnlySetError(path, {"agents[0].actuation.dc_gain_tolerance=1e-4"});
  INFO(e.ToString());
  CHECK(e.path == "agents[0].actuation.C");
  CHECK_THAT(e.message, Contains("model file") && Contains("crazyflie.yaml") &&
                            Contains("fails Assumption 1") && Contains("0.0001"));
  // A tolerance as large as the residual of dc_gain.yaml accepts it.
  LoadOk(BadSim("dc_gain.yaml"), {"agents[0].actuation.dc_gain_tolerance=0.5"});
}

// --- Command defects ----------------------------------------------------------

TEST_CASE("An unknown reference type lists the valid choices", "[loader]") {
  CheckOnlyError("unknown_reference_type", "agents[0].command.reference.type", 15, 15,
                 {"unknown reference type 'spiral'", "valid choices: sinusoid, circle, waypoints"});
}

TEST_CASE("Waypoint times that do not increase are an error at the offending time", "[loader]") {
  CheckOnlyError("waypoints_not_increasing", "agents[0].command.reference.points[2].t", 19, 17,
                 {"strictly increasing"});
}

TEST_CASE("A goto_goal command without a goal is a missing-key error", "[loader]") {
  CheckOnlyError("goto_goal_no_goal", "agents[0].command.goal", 12, 7,
                 {"missing required key 'goal'"});
}

// --- Simulation and initial-state defects --------------------------------------

TEST_CASE("dt = 0 is one error, at dt (the default dt_control follows it)", "[loader]") {
  CheckOnlyError("dt_zero", "simulation.dt", 15, 7, {"must be a finite number > 0"});
}

TEST_CASE("A negative dt is an error", "[loader]") {
  const LoadMessage e = OnlySetError(SourcePath(kSec6b), {"simulation.dt=-0.001"});
  CHECK(e.path == "simulation.dt");
  CHECK_THAT(e.message, Contains("> 0"));
}

TEST_CASE("dt_control that is not a multiple of dt is an error giving the ratio", "[loader]") {
  CheckOnlyError("dt_control_not_multiple", "simulation.dt_control", 16, 15,
                 {"integer multiple of dt", "2.5"});
}

TEST_CASE("Two agents starting closer than D are an error", "[loader]") {
  CheckOnlyError("agents_within_d", "agents[1].position", 13, 15,
                 {"0.5 m from agents[0].position", "inside the safety distance D = 0.6"});
}

TEST_CASE("An agent starting closer than D to an obstacle is an error", "[loader]") {
  CheckOnlyError("agent_near_obstacle", "obstacles[0].position", 7, 26,
                 {"0.3 m from agents[0].position", "inside the safety distance D = 0.6"});
}

TEST_CASE("A negative seed is an error", "[loader]") {
  CheckOnlyError("negative_seed", "simulation.seed", 17, 9, {">= 0", "got -3"});
}

TEST_CASE("keep_right: a range <= 0 is an error", "[loader][liveness]") {
  CheckOnlyError("keep_right_range_zero", "simulation.deadlock_breaking.range", 17, 0,
                 {"> 0", "got 0"});
}

TEST_CASE("keep_right: a range under another rule is an error", "[loader][liveness]") {
  CheckOnlyError("keep_right_range_other_rule", "simulation.deadlock_breaking.range", 17, 48,
                 {"keep_right only"});
}

TEST_CASE("keep_right: an angle of pi is an error", "[loader][liveness]") {
  CheckOnlyError("keep_right_angle_pi", "simulation.deadlock_breaking.angle", 17, 0, {"(0, pi)"});
}

TEST_CASE("record_every = 0 is an error", "[loader]") {
  CheckOnlyError("record_every_zero", "simulation.record_every", 17, 17, {"integer >= 1"});
}

// --- Good scenarios -------------------------------------------------------------

TEST_CASE("Every paper and more/ scenario loads without errors", "[loader]") {
  std::vector<std::string> files;
  for (const char* dir : {"scenarios/paper", "scenarios/more"}) {
    for (const auto& entry : std::filesystem::directory_iterator(SourcePath(dir))) {
      if (entry.path().extension() == ".yaml") files.push_back(entry.path().string());
    }
  }
  std::sort(files.begin(), files.end());
  CHECK(files.size() >= 7);
  for (const std::string& f : files) {
    const LoadResult r = LoadOk(f);
    // The only accepted warning is the paper's c_K = 1 < 1/c_A.
    for (const LoadMessage& w : r.warnings) CHECK_THAT(w.path, EndsWith(".c_K"));
  }
}

TEST_CASE("sec6c's sinusoid references are read as written", "[loader]") {
  const Scenario s = LoadOk(SourcePath(kSec6c)).scenario;
  REQUIRE(s.agents.size() == 3);
  const CommandSpec& c1 = s.agents[0].command;
  CHECK(c1.type == CommandSpec::Type::kTracking);
  CHECK(c1.reference == CommandSpec::Reference::kSinusoid);
  CHECK(c1.gain == 1.7);
  CHECK(c1.center == Eigen::Vector2d(0, 0));
  CHECK(c1.amplitude == Eigen::Vector2d(-1, -1));
  CHECK(c1.phase == Eigen::Vector2d(0, 0));
  CHECK(c1.period == 15.0);
  CHECK(s.agents[1].command.center == Eigen::Vector2d(-0.23, 0.23));
  CHECK(s.agents[1].command.amplitude == Eigen::Vector2d(1, 1));
  CHECK(s.agents[2].command.center == Eigen::Vector2d(0.23, -0.23));
  // Agents start on their references: p^r_2(0) = [1 - 0.23, 1 + 0.23].
  double pr[2], dpr[2];
  s.agents[1].command.ReferenceAt(0.0, pr, dpr);
  CHECK(pr[0] == Approx(s.agents[1].position[0]));
  CHECK(pr[1] == Approx(s.agents[1].position[1]));
  CHECK(s.simulation.dt == 0.001);
  CHECK(s.simulation.dt_control == 0.001);
  CHECK(s.simulation.duration == 15.0);
}

TEST_CASE("sec6b reads the Crazyflie model file relative to the scenario", "[loader]") {
  const Scenario s = LoadOk(SourcePath(kSec6b)).scenario;
  const ActuationSpec& a = s.agents[0].actuation;
  CHECK(a.type == ActuationSpec::Type::kLinear);
  CHECK_THAT(a.model_file, EndsWith("scenarios/paper/../models/crazyflie.yaml"));
  REQUIRE(a.A.rows() == 8);
  REQUIRE(a.A.cols() == 8);
  CHECK(a.A(0, 1) == 2.92);
  CHECK(a.A(7, 6) == -3.71);
  Eigen::MatrixXd A, B, C;
  safeqp::CrazyflieModel(&A, &B, &C);
  CHECK(a.A == A);
  CHECK(a.B == B);
  CHECK(a.C == C);
  CHECK(safeqp::DcGainResidual(a.A, a.B, a.C) < a.dc_gain_tolerance);
}

TEST_CASE("Omitted simulation keys take their defaults, and dt_control copies dt", "[loader]") {
  const Scenario s = LoadOk(GoodSim("sim_defaults.yaml")).scenario;
  CHECK(s.simulation.dt == 0.002);
  CHECK(s.simulation.dt_control == 0.002);
  CHECK(s.simulation.duration == 12.0);
  CHECK(s.simulation.seed == 1);
  CHECK(s.simulation.record_every == 1);
  const CommandSpec& sin = s.agents[0].command;
  CHECK(sin.gain == 1.0);
  CHECK(sin.phase == Eigen::Vector2d(0, 0));
  const CommandSpec& go = s.agents[1].command;
  CHECK(go.type == CommandSpec::Type::kGotoGoal);
  CHECK(go.gain == 1.0);
  CHECK(go.vmax == 1.0);
  CHECK(go.tolerance == 0.05);
  CHECK(s.agents[0].actuation.type == ActuationSpec::Type::kIdeal);
  CHECK(s.agents[0].initial_velocity.size() == 0);
  CHECK(s.agents[2].actuation.dc_gain_tolerance == 5e-3);
  CHECK_FALSE(s.agents[2].actuation.allow_unverified);
  // Without a simulation section every value is the default (1 ms steps).
  const Scenario e1 = LoadOk(SourcePath(kExample1)).scenario;
  CHECK(e1.simulation.dt == 1e-3);
  CHECK(e1.simulation.dt_control == 1e-3);
}

TEST_CASE("Every simulation key is read", "[loader]") {
  const LoadResult r = LoadOk(GoodSim("every_sim_key.yaml"));
  CHECK(r.warnings.empty());
  const Scenario& s = r.scenario;
  REQUIRE(s.agents.size() == 5);
  CHECK(s.simulation.dt == 0.0005);
  CHECK(s.simulation.dt_control == 0.002);
  CHECK(s.simulation.duration == 3.5);
  CHECK(s.simulation.seed == 42);
  CHECK(s.simulation.record_every == 4);

  const safeqp::AgentSpec& lin_file = s.agents[0];
  CHECK(lin_file.initial_velocity == Eigen::Vector2d(0.5, -0.5));
  CHECK(lin_file.actuation.type == ActuationSpec::Type::kLinear);
  CHECK(lin_file.actuation.model_file == GoodSim("lag2.model.yaml"));
  CHECK(lin_file.actuation.A == Eigen::Matrix2d(Eigen::Vector2d(-5, -5).asDiagonal()));
  CHECK(lin_file.actuation.B == Eigen::Matrix2d(Eigen::Vector2d(5, 5).asDiagonal()));
  CHECK(lin_file.actuation.C == Eigen::Matrix2d::Identity());
  CHECK(lin_file.actuation.dc_gain_tolerance == 0.01);
  CHECK(lin_file.actuation.time_scale_sigma == 0.1);
  CHECK(lin_file.actuation.gain_sigma == 0.05);
  CHECK(lin_file.command.velocity == Eigen::Vector2d(1, 0));

  const safeqp::AgentSpec& lin_inline = s.agents[1];
  CHECK(lin_inline.actuation.model_file.empty());
  CHECK(lin_inline.actuation.A == Eigen::Matrix2d(Eigen::Vector2d(-2, -4).asDiagonal()));
  CHECK(lin_inline.actuation.B == Eigen::Matrix2d(Eigen::Vector2d(2, 4).asDiagonal()));
  CHECK(lin_inline.actuation.allow_unverified);
  CHECK(lin_inline.command.type == CommandSpec::Type::kTracking);
  CHECK(lin_inline.command.reference == CommandSpec::Reference::kCircle);
  CHECK(lin_inline.command.gain == 2.0);
  CHECK(lin_inline.command.center == Eigen::Vector2d(1, 1));
  CHECK(lin_inline.command.radius == 0.5);
  CHECK(lin_inline.command.period == 10.0);
  CHECK(lin_inline.command.circle_phase == 0.25);

  const safeqp::AgentSpec& lag = s.agents[2];
  CHECK(lag.actuation.type == ActuationSpec::Type::kFirstOrder);
  CHECK(lag.actuation.tau == Eigen::Vector2d(0.1, 0.2));
  CHECK(lag.actuation.time_scale_sigma == 0.2);
  CHECK(lag.actuation.gain_sigma == 0.1);
  CHECK(lag.command.reference == CommandSpec::Reference::kWaypoints);
  CHECK(lag.command.gain == 1.5);
  CHECK(lag.command.waypoint_times == std::vector<double>{0.0, 1.5, 3.0});
  REQUIRE(lag.command.waypoints.size() == 3);
  CHECK(lag.command.waypoints[2] == Eigen::Vector2d(3, 1));

  const safeqp::AgentSpec& sat = s.agents[3];
  CHECK(sat.actuation.type == ActuationSpec::Type::kSaturatedLag);
  CHECK(sat.actuation.tau == Eigen::Vector2d(0.15, 0.25));
  CHECK(sat.actuation.vmax == Eigen::Vector2d(1.2, 1.3));
  CHECK(sat.actuation.amax == Eigen::Vector2d(3, 4));
  CHECK(sat.actuation.time_scale_sigma == 0.05);
  CHECK(sat.command.type == CommandSpec::Type::kGotoGoal);
  CHECK(sat.command.goal == Eigen::Vector2d(3, 3));
  CHECK(sat.command.gain == 0.8);
  CHECK(sat.command.vmax == 0.7);
  CHECK(sat.command.tolerance == 0.02);

  const safeqp::AgentSpec& sin = s.agents[4];
  CHECK(sin.actuation.type == ActuationSpec::Type::kIdeal);
  CHECK(sin.command.reference == CommandSpec::Reference::kSinusoid);
  CHECK(sin.command.center == Eigen::Vector2d(4, 1));
  CHECK(sin.command.amplitude == Eigen::Vector2d(0.5, 1));
  CHECK(sin.command.phase == Eigen::Vector2d(0, 1.5));
  CHECK(sin.command.period == 8.0);

  // The world starts the file model in the steady state of initial_velocity.
  const safeqp::SimWorld w = s.BuildWorld();
  REQUIRE(w.agents.size() == 5);
  REQUIRE(w.agents[0].model->state_dim() == 2);
  double v[2];
  w.agents[0].model->Output(w.agents[0].z0.data(), nullptr, v);
  CHECK(v[0] == Approx(0.5));
  CHECK(v[1] == Approx(-0.5));
  CHECK(w.agents[1].z0 == Eigen::Vector2d::Zero());
}

TEST_CASE("The simulation example of scenarios/README.md loads", "[loader]") {
  std::string readme;
  {
    std::FILE* f = std::fopen(SourcePath("scenarios/README.md").c_str(), "rb");
    REQUIRE(f != nullptr);
    char buffer[4096];
    std::size_t got;
    while ((got = std::fread(buffer, 1, sizeof buffer, f)) > 0) readme.append(buffer, got);
    std::fclose(f);
  }
  const std::size_t section = readme.find("## A simulation example");
  REQUIRE(section != std::string::npos);
  const std::size_t begin = readme.find("```yaml\n", section);
  REQUIRE(begin != std::string::npos);
  const std::size_t end = readme.find("```", begin + 8);
  REQUIRE(end != std::string::npos);
  // As a file in scenarios/: its model path is models/crazyflie.yaml.
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("safeqp_readme_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir / "models");
  std::filesystem::copy_file(SourcePath("scenarios/models/crazyflie.yaml"),
                             dir / "models/crazyflie.yaml",
                             std::filesystem::copy_options::overwrite_existing);
  const std::string path = (dir / "example.yaml").string();
  {
    std::FILE* f = std::fopen(path.c_str(), "wb");
    REQUIRE(f != nullptr);
    std::fwrite(readme.data() + begin + 8, 1, end - begin - 8, f);
    std::fclose(f);
  }
  const LoadResult r = LoadScenarioFile(path);
  std::filesystem::remove_all(dir);
  INFO(AllMessages(r));
  REQUIRE(r.ok());
  const Scenario& s = r.scenario;
  REQUIRE(s.agents.size() == 5);
  CHECK(s.agents[0].actuation.A(0, 1) == 2.92);
  CHECK(s.agents[1].command.reference == CommandSpec::Reference::kCircle);
  CHECK(s.agents[2].actuation.type == ActuationSpec::Type::kFirstOrder);
  CHECK(s.agents[3].actuation.type == ActuationSpec::Type::kSaturatedLag);
  CHECK(s.agents[4].actuation.type == ActuationSpec::Type::kIdeal);
  CHECK(s.agents[4].command.reference == CommandSpec::Reference::kWaypoints);
  CHECK(s.simulation.dt_control == 0.002);
  CHECK(s.simulation.seed == 7);
  CHECK(s.simulation.record_every == 10);
}

// --- --set overrides ------------------------------------------------------------

TEST_CASE("Option --set replaces a value in the document before it is read", "[loader]") {
  const std::string path = SourcePath(kSec6b);
  const Scenario s = LoadOk(path, {"agents[0].position=[-1.5,1.5]"}).scenario;
  CHECK(s.agents[0].position == Eigen::Vector2d(-1.5, 1.5));
  // Everything else is as in the file.
  CHECK(s.agents.size() == 1);
  CHECK(s.obstacles.size() == 2);
  CHECK(s.name == "sec6b");
  CHECK(s.agents[0].actuation.A(0, 1) == 2.92);

  const Scenario d = LoadOk(path, {"simulation.dt=0.0005"}).scenario;
  CHECK(d.simulation.dt == 0.0005);
  CHECK(d.simulation.dt_control == 0.001);  // Given in the file.
  CHECK(d.simulation.duration == 12.0);

  // Several overrides apply in order; a later one wins.
  const Scenario m =
      LoadOk(path, {"safety.D=0.5", "safety.D=0.55", "filters[0].delta=50"}).scenario;
  CHECK(m.safety.D == 0.55);
  CHECK(m.filters[0].delta == 50.0);
  CHECK(m.filters[0].barrier.D == 0.55);

  // A mapping value adds a key to a flow mapping of the file.
  const Scenario u =
      LoadOk(SourcePath(kSec6c),
             {"agents[0].actuation.uncertainty={time_scale_sigma: 0.2}", "simulation.seed=5"})
          .scenario;
  CHECK(u.agents[0].actuation.time_scale_sigma == 0.2);
  CHECK(u.agents[1].actuation.time_scale_sigma == 0.0);
  CHECK(u.agents[0].actuation.A(0, 1) == 2.92);
  CHECK(u.simulation.seed == 5);
}

TEST_CASE("Option --set creates missing mappings and sequences", "[loader]") {
  // example1 has no simulation section; sec6c has no obstacles.
  const Scenario e1 = LoadOk(SourcePath(kExample1), {"simulation.dt=0.002"}).scenario;
  CHECK(e1.simulation.dt == 0.002);
  CHECK(e1.simulation.dt_control == 0.002);
  const Scenario c = LoadOk(SourcePath(kSec6c), {"obstacles[0]={position: [3, 3]}"}).scenario;
  REQUIRE(c.obstacles.size() == 1);
  CHECK(c.obstacles[0].position == Eigen::Vector2d(3, 3));
}

TEST_CASE("Option --set appends a sequence entry at index [size]", "[loader]") {
  const Scenario s = LoadOk(SourcePath(kSec6b), {"obstacles[2]={position: [3,3]}"}).scenario;
  REQUIRE(s.obstacles.size() == 3);
  CHECK(s.obstacles[2].position == Eigen::Vector2d(3, 3));
  CHECK(s.obstacles[2].name == "obstacle2");
  CHECK(s.obstacles[0].name == "o1");
}

TEST_CASE("An error in an overridden field is reported against the --set", "[loader]") {
  const std::string spec = "filters[1].basis.n_p=4";
  const LoadMessage e = OnlySetError(SourcePath(kSec6b), {spec});
  INFO(e.ToString());
  CHECK(e.file == "--set " + spec);
  CHECK(e.line == 0);
  CHECK(e.path == "filters[1].basis.n_p");
  CHECK_THAT(e.message, Contains("odd") && Contains("got 4"));
  CHECK(e.ToString() == "--set " + spec + ": filters[1].basis.n_p: " + e.message);

  // Schema errors (here a type error) too.
  const LoadMessage t = OnlySetError(SourcePath(kSec6b), {"simulation.dt=abc"});
  CHECK(t.file == "--set simulation.dt=abc");
  CHECK(t.path == "simulation.dt");
  CHECK_THAT(t.message, Contains("expected a number"));
}

TEST_CASE("A --set path that does not exist is an error", "[loader]") {
  const std::string path = SourcePath(kSec6b);
  const LoadMessage idx = OnlySetError(path, {"agents[7].position=[1,1]"});
  CHECK(idx.file == "--set agents[7].position=[1,1]");
  CHECK_THAT(idx.message, Contains("agents has 1 entries") && Contains("0..0"));

  const LoadMessage key = OnlySetError(path, {"nosuchkey=1"});
  CHECK(key.file == "--set nosuchkey=1");
  CHECK(key.path == "nosuchkey");
  CHECK_THAT(key.message, Contains("unknown key 'nosuchkey'") && Contains("allowed keys"));

  const LoadMessage nested = OnlySetError(path, {"simulation.dtt=0.001"});
  CHECK(nested.path == "simulation.dtt");
  CHECK_THAT(nested.message, Contains("unknown key 'dtt'") && Contains("did you mean 'dt'"));

  const LoadMessage not_map = OnlySetError(path, {"name.x=1"});
  CHECK_THAT(not_map.message, Contains("name is not a mapping"));
}

TEST_CASE("A malformed --set is a clear error", "[loader]") {
  const std::string path = SourcePath(kSec6b);
  const LoadMessage dots = OnlySetError(path, {"a..b=1"});
  CHECK(dots.file == "--set a..b=1");
  CHECK_THAT(dots.message, Contains("malformed field path 'a..b'"));

  const LoadMessage no_eq = OnlySetError(path, {"simulation.dt"});
  CHECK(no_eq.file == "--set simulation.dt");
  CHECK_THAT(no_eq.message, Contains("expected PATH=VALUE"));

  const LoadMessage no_path = OnlySetError(path, {"=1"});
  CHECK_THAT(no_path.message, Contains("expected PATH=VALUE"));

  const LoadMessage bad_index = OnlySetError(path, {"agents[x].position=[1,1]"});
  CHECK_THAT(bad_index.message, Contains("malformed field path"));

  const LoadMessage not_yaml = OnlySetError(path, {"agents[0].position=[1,"});
  CHECK(not_yaml.file == "--set agents[0].position=[1,");
  CHECK_THAT(not_yaml.message, Contains("not valid YAML"));
}

TEST_CASE("Every bad --set is reported, and nothing is read after one", "[loader]") {
  const LoadResult r = LoadScenarioFile(SourcePath(kSec6b), {"a..b=1", "nokey", "safety.D=0.5"});
  INFO(AllMessages(r));
  REQUIRE(r.errors.size() == 2);
  CHECK(r.errors[0].file == "--set a..b=1");
  CHECK(r.errors[1].file == "--set nokey");
}

TEST_CASE("The stored scenario text records the overrides", "[loader]") {
  const std::string path = SourcePath(kSec6b);
  const Scenario plain = LoadOk(path).scenario;
  CHECK_THAT(plain.text, !Contains("--set"));
  const Scenario s =
      LoadOk(path, {"agents[0].position=[-1.5,1.5]", "simulation.dt=0.0005"}).scenario;
  CHECK_THAT(s.text, StartsWith(plain.text));
  CHECK_THAT(s.text, Contains("--set") && Contains("agents[0].position=[-1.5,1.5]") &&
                         Contains("simulation.dt=0.0005"));
}

}  // namespace

TEST_CASE("A barrier problem is one error under safety, not one more per filter", "[loader]") {
  // sec6b has two filters, each with a copy of safety.
  const LoadMessage e = OnlySetError(SourcePath(kSec6b), {"safety.D_s=0.5"});
  CHECK(e.path == "safety.D_s");
  CHECK_THAT(e.message, Contains("greater than D"));
}
