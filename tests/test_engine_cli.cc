// Bad input of the many-agent engine's knobs (simulation.culling, --threads)
// and the promise that `run --threads K` writes the same numbers for every K.
#include <catch2/catch.hpp>
#include <string>
#include <vector>

#include "cli_sandbox.h"
#include "safeqp/io/scenario_loader.h"

namespace {

using Catch::Matchers::Contains;

const char* kBase = R"(name: culling
safety: {D: 0.2, D_s: 0.4, alpha_V: {family: linear, c: 0.3}}
agents:
  - {position: [0, 0], command: {type: constant, velocity: [1, 0]}}
  - {position: [3, 0.1], command: {type: constant, velocity: [-1, 0]}}
  - {position: [1.5, 2], command: {type: constant, velocity: [0, -1]}}
filters:
  - {name: rp, type: rp}
  - {name: rprf, type: rprf, basis: {type: polygon, n_p: 11}, c_P: 1}
simulation: {dt: 0.01, duration: 0.5)";

std::string Scenario(const std::string& simulation_extra) {
  return std::string(kBase) + simulation_extra + "}\n";
}

std::string Errors(const safeqp::LoadResult& r) {
  std::string all;
  for (const auto& e : r.errors) all += e.ToString() + "\n";
  return all;
}

}  // namespace

TEST_CASE("simulation.culling accepts exact, none and a near radius", "[engine][loader]") {
  using Mode = safeqp::CullingConfig::Mode;
  auto r = safeqp::LoadScenarioString(Scenario(", culling: none"));
  REQUIRE(r.ok());
  CHECK(r.scenario.simulation.culling.mode == Mode::kNone);
  r = safeqp::LoadScenarioString(Scenario(", culling: {mode: exact, near_radius: 2.5}"));
  REQUIRE(r.ok());
  CHECK(r.scenario.simulation.culling.mode == Mode::kExact);
  CHECK(r.scenario.simulation.culling.near_radius == 2.5);
  r = safeqp::LoadScenarioString(Scenario(""));
  REQUIRE(r.ok());
  CHECK(r.scenario.simulation.culling.mode == Mode::kExact);
  CHECK(r.scenario.simulation.culling.Radius(r.scenario.safety) == Approx(1.2));  // 3 D_s
}

TEST_CASE("simulation.culling errors are located and say what is allowed", "[engine][loader]") {
  struct Case {
    std::string extra, fragment;
  };
  for (const Case& c :
       {Case{", culling: nearest", "unknown culling mode 'nearest'; valid choices"},
        Case{", culling: {mode: exact, near_radius: 0.3}",
             "simulation.culling.near_radius: must be 0 (automatic) or a number > D_s = 0.4"},
        Case{", culling: {mode: exact, near_radius: -1}", "near_radius"},
        Case{", culling: {radius: 2}", "unknown key 'radius'"},
        Case{", culling: [exact]", "culling"}}) {
    const auto r = safeqp::LoadScenarioString(Scenario(c.extra), "s.yaml");
    INFO(c.extra << "\n" << Errors(r));
    CHECK_FALSE(r.ok());
    CHECK_THAT(Errors(r), Contains(c.fragment) && Contains("s.yaml:"));
  }
}

TEST_CASE("run --threads rejects counts outside [0, 256] with exit 2", "[engine][cli]") {
  Sandbox box;
  { std::ofstream(box.work() / "s.yaml") << Scenario(""); }
  for (const std::string bad : {"-1", "257", "two"}) {
    const Result r = box.Run({"run", "s.yaml", "-o", "out.h5", "--threads", bad});
    INFO(Show(r));
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Contains("threads"));
    CHECK_FALSE(fs::exists(box.work() / "out.h5"));
  }
}

TEST_CASE("run --threads K prints the same metrics for K = 1, 2 and 3", "[engine][cli]") {
  Sandbox box;
  { std::ofstream(box.work() / "s.yaml") << Scenario(""); }
  std::string first;
  for (const std::string k : {"1", "2", "3"}) {
    const Result r = box.Run({"run", "s.yaml", "-o", "out" + k + ".h5", "--threads", k, "--json"});
    INFO(Show(r));
    REQUIRE(r.code == 0);
    // The JSON names the output file; everything else must be identical.
    std::string json = r.out;
    const std::string name = "out" + k + ".h5";
    json.replace(json.find(name), name.size(), "OUT");
    if (first.empty()) {
      first = json;
    } else {
      CHECK(json == first);
    }
  }
}
