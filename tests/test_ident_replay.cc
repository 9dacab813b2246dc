// `safeqp replay`: a log written from a safeqp simulation (Simulate, the Sec. VI-C
// swap with references sampled at 20 Hz as waypoints) must be reproduced by the
// replay: closed-loop positions equal to the logged ones, the recomputed v* equal
// to the logged v*, the open-loop prediction exact. Bad inputs (missing columns,
// a sample without every agent, agent counts that disagree) are located errors
// with exit code 2.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "cli_sandbox.h"
#include "safeqp/core/actuation.h"
#include "safeqp/core/simulator.h"
#include "safeqp/ident/replay.h"

namespace {

using Catch::Matchers::Contains;
using safeqp::FilterParams;
using safeqp::FilterType;

constexpr double kDt = 0.05;  // the log's 20 Hz
constexpr int kSteps = 200;   // 10 s

/// The Sec. VI-C references p^r_i(t) (c = cos(2 pi t / 15)).
Eigen::Vector2d Reference(int agent, double t) {
  const double c = std::cos(2.0 * M_PI * t / 15.0);
  if (agent == 0) return {-c, -c};
  if (agent == 1) return {c - 0.23, c + 0.23};
  return {c + 0.23, c - 0.23};
}

FilterParams Filter(FilterType type) {
  FilterParams fp;
  fp.name = safeqp::ToString(type);
  fp.type = type;
  fp.barrier.D = 0.2;
  fp.barrier.D_s = 0.3;
  fp.barrier.alpha_c = 0.3;
  fp.delta = 100;
  fp.n_p = 11;
  fp.c_K = 1;
  fp.c_P = 1;
  return fp;
}

/// Simulates the swap with `filter` at dt = dt_control = 0.05 s and the paper's
/// model; references are waypoints at the logged samples (so dp^r/dt is the
/// forward difference the replay is told to use, 0 at the last sample).
/// `steady`: each agent starts in the model's steady state for its first v*
/// (found by a first run: v* at t = 0 does not depend on z).
safeqp::MemorySink SimulateSwap(FilterType type, bool steady = false) {
  Eigen::MatrixXd A, B, C;
  safeqp::CrazyflieModel(&A, &B, &C);
  std::shared_ptr<const safeqp::ActuationModel> model = safeqp::MakeLinearModel(A, B, C);
  safeqp::SimWorld world;
  world.D = 0.2;
  for (int i = 0; i < 3; ++i) {
    safeqp::SimAgent a;
    a.name = "q" + std::to_string(i + 1);
    a.model = model;
    a.p0 = Reference(i, 0.0);
    a.z0 = Eigen::VectorXd::Zero(model->state_dim());
    if (steady) {
      const safeqp::MemorySink first = SimulateSwap(type);
      model->SteadyState(first.v_star.data() + 2 * i, a.z0.data());
    }
    a.command.type = safeqp::CommandSpec::Type::kTracking;
    a.command.reference = safeqp::CommandSpec::Reference::kWaypoints;
    a.command.gain = 1.7;
    // The logged samples, and one before the first (a waypoint reference is held,
    // dp^r/dt = 0, at and before its first point and from its last one on; the
    // replay's forward difference is 0 only at the last sample).
    for (int k = -1; k < kSteps; ++k) {
      a.command.waypoint_times.push_back(k * kDt);
      a.command.waypoints.push_back(Reference(i, k * kDt));
    }
    world.agents.push_back(a);
  }
  safeqp::SimulationConfig config;
  config.dt = kDt;
  config.dt_control = kDt;
  config.duration = kSteps * kDt;
  REQUIRE(config.Validate().empty());
  const FilterParams fp = Filter(type);
  REQUIRE(!safeqp::HasErrors(fp.Validate(2)));
  auto filter = safeqp::SafetyFilter::Create(fp, 2);
  safeqp::MemorySink sink;
  const safeqp::RunSummary s = safeqp::Simulate(world, *filter, config, &sink);
  REQUIRE(s.status == safeqp::RunStatus::kCompleted);
  return sink;
}

/// Writes phase `state` of a log in the flight log's format (one row per agent
/// per sample, 17 significant digits). Frames 0 .. kSteps - 1 (the last frame
/// holds v* without a control update). `skip_row` drops one row (-1: none).
void AppendLog(std::ofstream& out, int state, const safeqp::MemorySink& sink, int skip_row = -1) {
  int row = 0;
  char buf[1024];
  for (int k = 0; k < kSteps; ++k) {
    for (int i = 0; i < 3; ++i, ++row) {
      if (row == skip_row) continue;
      const size_t at = (static_cast<size_t>(k) * 3 + i) * 2;
      const Eigen::Vector2d pr = Reference(i, k * kDt);
      std::snprintf(buf, sizeof(buf),
                    "%d %d %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g 0.3 0.3\n", state,
                    i, sink.t[k], sink.p[at], sink.p[at + 1], pr[0], pr[1], sink.v_c[at],
                    sink.v_c[at + 1], sink.v_star[at], sink.v_star[at + 1]);
      out << buf;
    }
  }
}

const char* kHeader =
    "state No tNow realX realY aimX aimY ubarX ubarY uresX uresY SAFE_DS ALPHA_V\n";

std::string Config(const std::string& log, int agents = 3, const std::string& extra_models = "") {
  return "log:\n"
         "  file: " +
         log +
         "\n"
         "  position: [realX, realY]\n"
         "  reference: [aimX, aimY]\n"
         "  command: [ubarX, ubarY]\n"
         "  safe_velocity: [uresX, uresY]\n"
         "  D_s: SAFE_DS\n"
         "  alpha_V: ALPHA_V\n"
         "agents: " +
         std::to_string(agents) +
         "\n"
         "controller: {gain: 1.7, reference_rate: forward}\n"
         "safety: {D: 0.2, delta: 100}\n"
         "phases:\n"
         "  - {name: rp, value: 55, filter: rp}\n"
         "  - {name: rprf, value: 56, filter: rprf, n_p: 11, c_K: 1, c_P: 1}\n"
         "models:\n"
         "  - {name: paper, type: paper}\n" +
         extra_models;
}

void WriteFile(const fs::path& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
}

/// A synthetic log of both phases and its config in `dir`.
void WriteSyntheticCase(const fs::path& dir, int skip_row = -1) {
  std::ofstream log(dir / "log.txt");
  log << kHeader;
  AppendLog(log, 55, SimulateSwap(FilterType::kRp), skip_row);
  AppendLog(log, 56, SimulateSwap(FilterType::kRprf));
}

}  // namespace

TEST_CASE("Replay reproduces a log written from a safeqp simulation", "[ident][replay]") {
  Sandbox box;
  WriteSyntheticCase(box.work());
  WriteFile(box.work() / "replay.yaml", Config("log.txt", 3, "  - {name: ideal, type: ideal}\n"));
  safeqp::ident::ReplayConfig config;
  std::vector<safeqp::LoadMessage> errors, warnings;
  REQUIRE(safeqp::ident::ReadReplayConfig((box.work() / "replay.yaml").string(), &config, &errors));
  std::vector<safeqp::ident::ReplayModel> models;
  REQUIRE(safeqp::ident::BuildReplayModels(config, &models, &errors));
  std::vector<safeqp::ident::PhaseLog> logs;
  REQUIRE(safeqp::ident::ReadReplayLog(config, &logs, &errors, &warnings));
  REQUIRE(logs.size() == 2);
  for (const safeqp::ident::PhaseLog& log : logs) {
    INFO("phase " << log.spec.name);
    CHECK(log.samples() == kSteps);
    CHECK(log.segments() == 1);
    CHECK(log.D_s_logged);
    CHECK(log.D_s == 0.3);
    const safeqp::ident::PhaseReplay r = safeqp::ident::ReplayPhase(config, log, models);
    // The logged command is the controller's: recomputing it from the logged
    // positions gives it back.
    CHECK(r.command_max < 1e-12);
    // The filter recomputed from the logged positions and commands is the
    // simulation's filter: it agrees everywhere.
    CHECK(r.check.max < 1e-9);
    CHECK(r.check.agree_fraction == 1.0);
    CHECK(r.check.active_logged == r.check.active_both);
    CHECK(r.check.active_recomputed == r.check.active_both);
    CHECK(r.check.active_logged > 0);  // the filter acted: the agreement is not trivial
    const safeqp::ident::ModelReplay& paper = r.models[0];
    // Closed loop with the model that made the log: the same trajectory.
    CHECK(paper.closed.max < 1e-9);
    CHECK(paper.closed.min_distance.value == Approx(r.min_distance_measured.value).margin(1e-9));
    CHECK(paper.closed.min_distance.time == Approx(r.min_distance_measured.time).margin(1e-9));
    for (int i = 0; i < 3; ++i) {
      CHECK(paper.closed.vstar_jump[i].time == Approx(r.vstar_jump_logged[i].time).margin(1e-9));
      CHECK(paper.closed.vstar_jump[i].value == Approx(r.vstar_jump_logged[i].value).epsilon(1e-6));
    }
    for (int k = 0; k < log.samples(); ++k) {
      for (int q = 0; q < 6; ++q) {
        const size_t at = static_cast<size_t>(k) * 6 + q;
        REQUIRE(std::fabs(paper.closed.v_star[at] - log.v_star[at]) < 1e-9);
      }
    }
    // Open loop with the logged v*: the model's prediction is exact.
    CHECK(paper.open.position_rms < 1e-9);
    CHECK(paper.open.fit[0] > 99.9999);
    CHECK(paper.open.fit[1] > 99.9999);
    // Another model (ideal actuation) does not reproduce the flight: the
    // figures can tell models apart.
    const safeqp::ident::ModelReplay& ideal = r.models[1];
    CHECK(ideal.closed.max > 1e-3);
    CHECK(ideal.open.fit[0] < 99.0);
  }
}

TEST_CASE("Replay search finds the log's filter parameters", "[ident][replay]") {
  Sandbox box;
  WriteSyntheticCase(box.work());
  // The log's D_s/alpha_V columns are dropped: the config's defaults (0.34, 0.2)
  // are wrong, and the grid holds the true values.
  std::string cfg = Config("log.txt");
  cfg.replace(cfg.find("  D_s: SAFE_DS\n"), 15, "");
  cfg.replace(cfg.find("  alpha_V: ALPHA_V\n"), 19, "");
  cfg.replace(cfg.find("safety: {D: 0.2, delta: 100}"), 28,
              "safety: {D: 0.2, D_s: 0.34, alpha_V: 0.2, delta: 100}");
  cfg += "search: {D_s: [0.26, 0.3, 0.34], alpha_V: [0.2, 0.3, 0.4]}\n";
  WriteFile(box.work() / "replay.yaml", cfg);
  Result r = box.Run({"replay", "replay.yaml", "-o", "out.h5", "--json"});
  INFO(r.out << r.err);
  REQUIRE(r.code == 0);
  CHECK_THAT(r.out, Contains("\"best_D_s\":0.3,\"best_alpha_V\":0.3,\"best_rms\":0"));
  CHECK(fs::exists(box.work() / "out.h5"));
}

TEST_CASE("Replay bad input: located errors, exit 2", "[ident][replay]") {
  Sandbox box;
  SECTION("a needed column is missing from the log") {
    WriteSyntheticCase(box.work());
    std::string cfg = Config("log.txt");
    cfg.replace(cfg.find("[ubarX, ubarY]"), 14, "[ubarX, vcY]");
    WriteFile(box.work() / "replay.yaml", cfg);
    Result r = box.Run({"replay", "replay.yaml", "-o", "out.h5"});
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Contains("log.txt:1:"));
    CHECK_THAT(r.err, Contains("no column named 'vcY'"));
    CHECK(!fs::exists(box.work() / "out.h5"));
  }
  SECTION("a sample of a phase holds fewer than the 3 agents") {
    WriteSyntheticCase(box.work(), 3 * 17 + 2);  // agent 2 missing at sample 17
    WriteFile(box.work() / "replay.yaml", Config("log.txt"));
    Result r = box.Run({"replay", "replay.yaml", "-o", "out.h5"});
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Contains("log.txt:" + std::to_string(2 + 3 * 17) + ":"));
    CHECK_THAT(r.err, Contains("has 2 of the 3 agents (missing No = 2)"));
  }
  SECTION("the config expects another number of agents than the log has") {
    WriteSyntheticCase(box.work());
    WriteFile(box.work() / "replay.yaml", Config("log.txt", 4));
    Result r = box.Run({"replay", "replay.yaml", "-o", "out.h5"});
    CHECK(r.code == 2);
    CHECK_THAT(r.err,
               Contains("replay.yaml:9:9: agents: phase 'rp' (state == 55): the log has 3 agents"));
    CHECK_THAT(r.err, Contains("the config expects 4"));
  }
  SECTION("a phase the log does not have") {
    WriteSyntheticCase(box.work());
    std::string cfg = Config("log.txt");
    cfg.replace(cfg.find("value: 56"), 9, "value: 57");
    WriteFile(box.work() / "replay.yaml", cfg);
    Result r = box.Run({"replay", "replay.yaml", "-o", "out.h5"});
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Contains("replay.yaml:14:5: phases[1]: phase 'rprf' (state == 57): the log"));
  }
  SECTION("unknown keys, bad enums and a bad --model are errors") {
    WriteSyntheticCase(box.work());
    WriteFile(box.work() / "replay.yaml", Config("log.txt") + "speed: 3\n");
    Result r = box.Run({"replay", "replay.yaml", "-o", "out.h5"});
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Contains("replay.yaml:17:1"));
    CHECK_THAT(r.err, Contains("speed"));
    std::string cfg = Config("log.txt");
    cfg.replace(cfg.find("filter: rp}"), 11, "filter: cbf}");
    WriteFile(box.work() / "replay.yaml", cfg);
    r = box.Run({"replay", "replay.yaml", "-o", "out.h5"});
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Contains("unknown value 'cbf'"));
    WriteFile(box.work() / "replay.yaml", Config("log.txt"));
    r = box.Run({"replay", "replay.yaml", "-o", "out.h5", "--model", "x=missing.yaml"});
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Contains("missing.yaml"));
  }
}

TEST_CASE("Replay of the paper's flight runs and writes every part", "[ident][replay]") {
  Sandbox box;
  Result r = box.Run(
      {"replay", SourcePath("scenarios/replay/sec6c_flight.yaml"), "-o", "flight.h5", "--json"});
  INFO(r.out << r.err);
  REQUIRE(r.code == 0);
  CHECK_THAT(r.out, Contains("\"name\":\"rp\",\"value\":55,\"filter\":\"rp\""));
  CHECK_THAT(r.out, Contains("\"name\":\"rprf\",\"value\":56,\"filter\":\"rprf\""));
  CHECK_THAT(r.out, Contains("\"samples\":561,\"segments\":2"));
  CHECK_THAT(r.out, Contains("\"samples\":261,\"segments\":1"));
  CHECK(fs::exists(box.work() / "flight.h5"));
}

TEST_CASE("Replay starts from the steady state of the first logged v* when asked",
          "[ident][replay]") {
  Sandbox box;
  {
    std::ofstream log(box.work() / "log.txt");
    log << kHeader;
    AppendLog(log, 55, SimulateSwap(FilterType::kRp, true));
    AppendLog(log, 56, SimulateSwap(FilterType::kRprf, true));
  }
  for (const bool steady : {true, false}) {
    WriteFile(box.work() / "replay.yaml",
              Config("log.txt") + (steady ? "initial_state: steady\n" : "initial_state: rest\n"));
    Result r = box.Run({"replay", "replay.yaml", "-o", "out.h5", "--json"});
    INFO(r.out << r.err);
    REQUIRE(r.code == 0);
    // The first phase's closed-loop figures of the paper's model.
    const std::string json = r.out;
    const std::string key = "\"closed_loop\":{\"rms\":";
    const auto at = json.find(key);
    REQUIRE(at != std::string::npos);
    const double rms = std::stod(json.substr(at + key.size()));
    INFO("closed-loop rms " << rms);
    if (steady) {
      CHECK(rms < 1e-9);
    } else {
      CHECK(rms > 1e-4);  // starting at rest is another flight
    }
  }
}
