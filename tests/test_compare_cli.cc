// `safeqp compare` (io/result_compare.h) end to end: two runs of one scenario
// agree; a changed scenario parameter is listed with the metrics it moved;
// tolerances; and bad input (not a safeqp file, two kinds, two scenarios, a
// metric in one file only) exits 2 with a message naming the file.
#include <yaml-cpp/yaml.h>

#include <catch2/catch.hpp>
#include <fstream>
#include <string>
#include <vector>

#include "cli_sandbox.h"

namespace {

using Catch::Matchers::Contains;

const std::string kSec6b = SourcePath("scenarios/paper/sec6b.yaml");
const std::string kSec6c = SourcePath("scenarios/paper/sec6c.yaml");
const std::string kExample2 = SourcePath("scenarios/paper/example2.yaml");
const std::string kSweepDir = SourcePath("tests/fixtures/sweep/");

/// The (where, metric) pairs that `compare --json` lists as differing.
std::vector<std::pair<std::string, std::string>> Differing(const std::string& json) {
  std::vector<std::pair<std::string, std::string>> out;
  const YAML::Node n = YAML::Load(json);
  for (const YAML::Node& m : n["metrics"]) {
    if (m["differs"].as<bool>()) {
      out.emplace_back(m["where"].as<std::string>(), m["metric"].as<std::string>());
    }
  }
  return out;
}

bool Lists(const std::vector<std::pair<std::string, std::string>>& v, const std::string& where,
           const std::string& metric) {
  for (const auto& p : v) {
    if (p.first == where && p.second == metric) return true;
  }
  return false;
}

}  // namespace

TEST_CASE("compare: two runs of one scenario agree in every metric", "[cli][compare]") {
  Sandbox box;
  REQUIRE(box.Run({"run", kSec6b, "-o", "a.h5"}).code == 0);
  REQUIRE(box.Run({"run", kSec6b, "-o", "b.h5"}).code == 0);
  const Result r = box.Run({"compare", "a.h5", "b.h5", "--json", "--all"});
  INFO(Show(r));
  REQUIRE(r.code == 0);
  const YAML::Node n = YAML::Load(r.out);
  CHECK(n["kind"].as<std::string>() == "trace");
  CHECK(n["scenario"].as<std::string>() == "sec6b");
  CHECK_FALSE(n["differs"].as<bool>());
  // Every metric of both runs, and every dataset, was compared.
  bool min_distance = false, p = false;
  for (const YAML::Node& m : n["metrics"]) {
    CHECK(m["beyond"].as<long>() == 0);
    min_distance = min_distance || (m["where"].as<std::string>() == "/rprf" &&
                                    m["metric"].as<std::string>() == "min_distance");
    p = p || (m["where"].as<std::string>() == "/rp" && m["metric"].as<std::string>() == "p" &&
              m["elements"].as<long>() > 1000);
  }
  CHECK(min_distance);
  CHECK(p);
  const Result table = box.Run({"compare", "a.h5", "b.h5"});
  CHECK(table.code == 0);
  CHECK_THAT(table.out, Contains("0 beyond tolerance"));
}

TEST_CASE("compare: sec6b with delta 50 instead of 100 lists the changed metrics",
          "[cli][compare]") {
  Sandbox box;
  REQUIRE(box.Run({"run", kSec6b, "-o", "a.h5"}).code == 0);
  REQUIRE(box.Run({"run", kSec6b, "-o", "b.h5", "--set", "filters[0].delta=50", "--set",
                   "filters[1].delta=50"})
              .code == 0);
  const Result r = box.Run({"compare", "a.h5", "b.h5", "--json"});
  INFO(Show(r));
  REQUIRE(r.code == 1);
  const auto diff = Differing(r.out);
  // The parameter itself, and what it moved: the relaxation d_i it bounds.
  CHECK(Lists(diff, "/rp", "delta"));
  CHECK(Lists(diff, "/rprf", "delta"));
  CHECK(Lists(diff, "/rp", "d"));
  CHECK(Lists(diff, "/rprf", "d"));
  // Unchanged things are not listed.
  CHECK_FALSE(Lists(diff, "/rp", "t"));
  CHECK_FALSE(Lists(diff, "/rprf", "D"));
  CHECK_FALSE(Lists(diff, "/obstacles", "names"));
  // The note says the scenario texts differ (the --set lines).
  CHECK_THAT(r.out, Contains("scenario texts differ"));
  // The table names them too.
  const Result table = box.Run({"compare", "a.h5", "b.h5"});
  CHECK(table.code == 1);
  CHECK_THAT(table.out, Contains("rp/delta") && Contains("rprf/d "));
  // A tolerance that admits the change of d (and of delta) per metric.
  std::vector<std::string> args = {"compare", "a.h5", "b.h5", "--json"};
  for (const auto& [where, metric] : diff) {
    if (metric == "delta" || metric == "d") {
      args.push_back("--tol");
      args.push_back(where.substr(1) + "/" + metric + "=100,0");
    }
  }
  const Result relaxed = box.Run(args);
  INFO(Show(relaxed));
  CHECK(relaxed.code == (Differing(relaxed.out).empty() ? 0 : 1));
  CHECK_FALSE(Lists(Differing(relaxed.out), "/rp", "d"));
  CHECK_FALSE(Lists(Differing(relaxed.out), "/rprf", "delta"));
}

TEST_CASE("compare: two maps of one scenario agree, a changed parameter differs",
          "[cli][compare]") {
  Sandbox box;
  REQUIRE(box.Run({"map", kExample2, "-o", "a.h5", "--grid", "21"}).code == 0);
  REQUIRE(box.Run({"map", kExample2, "-o", "b.h5", "--grid", "21"}).code == 0);
  // The same scenario with another delta (map has no --set: an edited copy).
  std::string text = ReadText(kExample2);
  const std::size_t at = text.find("delta: 100");
  REQUIRE(at != std::string::npos);
  text.replace(at, 10, "delta: 20");
  {
    std::ofstream f(box.work() / "example2_delta20.yaml");
    f << text;
  }
  REQUIRE(box.Run({"map", "example2_delta20.yaml", "-o", "c.h5", "--grid", "21"}).code == 0);
  const Result same = box.Run({"compare", "a.h5", "b.h5", "--json"});
  INFO(Show(same));
  CHECK(same.code == 0);
  CHECK(YAML::Load(same.out)["kind"].as<std::string>() == "map");
  const Result changed = box.Run({"compare", "a.h5", "c.h5", "--json"});
  INFO(Show(changed));
  CHECK(changed.code == 1);
  const std::string first_filter =
      YAML::LoadFile(kExample2)["filters"][0]["name"].as<std::string>();
  CHECK(Lists(Differing(changed.out), "/" + first_filter, "delta"));
}

TEST_CASE("compare: two sweep tables agree, another seed differs, another sweep is bad input",
          "[cli][compare]") {
  Sandbox box;
  REQUIRE(box.Run({"sweep", kSweepDir + "other.yaml", "-o", "a.h5", "--quiet"}).code == 0);
  REQUIRE(box.Run({"sweep", kSweepDir + "other.yaml", "-o", "b.h5", "--quiet", "-j", "2"}).code ==
          0);
  const Result same = box.Run({"compare", "a.h5", "b.h5", "--json"});
  INFO(Show(same));
  CHECK(same.code == 0);
  CHECK(YAML::Load(same.out)["kind"].as<std::string>() == "sweep");
  CHECK(YAML::Load(same.out)["scenario"].as<std::string>() == "sweep_base");
  // The same sweep with another seed: the uncertain actuation draws other time scales.
  {
    std::ofstream f(box.work() / "seeded.yaml");
    f << "base: " << kSweepDir << "base.yaml\nseed: 99\naxes:\n"
      << "  - {path: \"agents[0].position[0]\", values: [-1.2, -1.1]}\n";
  }
  REQUIRE(box.Run({"sweep", "seeded.yaml", "-o", "c.h5", "--quiet"}).code == 0);
  const Result seeded = box.Run({"compare", "a.h5", "c.h5", "--json"});
  INFO(Show(seeded));
  CHECK(seeded.code == 1);
  CHECK(Lists(Differing(seeded.out), "/results", "seed"));
  CHECK(Lists(Differing(seeded.out), "/results", "min_distance"));
  CHECK_FALSE(Lists(Differing(seeded.out), "/results", "run"));
  // A sweep over other parameters.
  REQUIRE(box.Run({"sweep", kSweepDir + "grid.yaml", "-o", "g.h5", "--quiet"}).code == 0);
  const Result other = box.Run({"compare", "a.h5", "g.h5"});
  INFO(Show(other));
  CHECK(other.code == 2);
  CHECK_THAT(other.err, Contains("different parameters"));
}

TEST_CASE("compare: bad input exits 2 with a message and is never a difference", "[cli][compare]") {
  Sandbox box;
  REQUIRE(box.Run({"run", kSec6b, "-o", "a.h5"}).code == 0);
  REQUIRE(box.Run({"run", kSec6b, "-o", "rprf_only.h5", "--filter", "rprf"}).code == 0);
  REQUIRE(box.Run({"run", kSec6c, "-o", "c.h5", "--set", "simulation.duration=0.2"}).code == 0);
  REQUIRE(box.Run({"map", kExample2, "-o", "m.h5", "--grid", "11"}).code == 0);
  {
    std::ofstream f(box.work() / "text.h5");
    f << "not an HDF5 file\n";
  }
  struct Case {
    std::vector<std::string> args;
    std::string message;
  };
  const std::vector<Case> cases = {
      {{"compare", "a.h5", "text.h5"}, "text.h5: not an HDF5 file"},
      {{"compare", "a.h5", "missing.h5"}, "missing.h5: cannot read"},
      {{"compare", "a.h5", "c.h5"}, "different scenarios"},
      {{"compare", "a.h5", "m.h5"}, "two of one kind"},
      {{"compare", "a.h5", "rprf_only.h5"}, "rprf_only.h5: no group /rp"},
      {{"compare", "a.h5", "a.h5", "--tol", "min_distance=1e-3"}, "METRIC=ABS,REL"},
      {{"compare", "a.h5", "a.h5", "--tol", "min_distance=x,0"}, "numbers >= 0"},
  };
  for (const Case& c : cases) {
    const Result r = box.Run(c.args);
    INFO(Show(r));
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Contains(c.message));
    CHECK(r.out.empty());
  }
  // A trace that records fewer fields: a metric in one file only.
  REQUIRE(box.Run({"run", kSec6b, "-o", "few.h5", "--set", "output.fields=[p, v_star]"}).code == 0);
  const Result few = box.Run({"compare", "a.h5", "few.h5"});
  INFO(Show(few));
  CHECK(few.code == 2);
  CHECK_THAT(few.err, Contains("few.h5: no dataset"));
}
