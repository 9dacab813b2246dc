// The sweep engine (io/sweep_engine.h): one identity over the sweep's texts
// and every model file a point reads; runs built from the fingerprinted base
// text, not the file; a sweep run as a library call, its records in memory;
// and a run kept in memory written as the trace a sink fed during the run
// writes.
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>

#include "safeqp/core/safety_filter.h"
#include "safeqp/core/simulator.h"
#include "safeqp/core/sweep.h"
#include "safeqp/io/h5_reader.h"
#include "safeqp/io/h5_writer.h"
#include "safeqp/io/results_table.h"
#include "safeqp/io/scenario_loader.h"
#include "safeqp/io/sweep_engine.h"
#include "safeqp/io/sweep_loader.h"
#include "safeqp/io/trace_writer.h"

using namespace safeqp;

namespace {

const std::string kSource = std::string(SAFEQP_SOURCE_DIR);

std::string TempDir() {
  char tmpl[] = "/tmp/safeqp_engine_test_XXXXXX";
  const char* d = ::mkdtemp(tmpl);
  REQUIRE(d != nullptr);
  return d;
}

std::string Read(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// A base scenario (the fixture's, 0.2 s) in `d` and a sweep of `axes` on it.
SweepSpec WriteSweep(const std::string& d, const std::string& base, const std::string& axes) {
  std::ofstream(d + "/base.yaml") << base;
  std::ofstream(d + "/sweep.yaml") << "base: base.yaml\nseed: 4\naxes:\n" << axes;
  const SweepLoadResult r = LoadSweepFile(d + "/sweep.yaml");
  for (const LoadMessage& e : r.errors) INFO(e.ToString());
  REQUIRE(r.ok());
  return r.spec;
}

std::string FixtureBase() {
  std::string s = Read(kSource + "/tests/fixtures/sweep/base.yaml");
  const std::string from = "duration: 1.0";
  REQUIRE(s.find(from) != std::string::npos);
  s.replace(s.find(from), from.size(), "duration: 0.2");
  return s;
}

double Number(const RunRecord& r, const std::string& name) {
  for (const auto& [n, v] : r.numbers) {
    if (n == name) return v;
  }
  FAIL("no metric " << name);
  return 0;
}

}  // namespace

TEST_CASE("A sweep's identity hashes its texts and every model file some point reads",
          "[sweep][sweep_engine]") {
  const std::string d = TempDir();
  const std::string model = Read(kSource + "/scenarios/models/crazyflie.yaml");
  std::ofstream(d + "/m1.yaml") << model;
  std::ofstream(d + "/m2.yaml") << model << "# another file\n";
  std::string base = Read(kSource + "/scenarios/paper/sec6b.yaml");
  const std::string from = "../models/crazyflie.yaml";
  REQUIRE(base.find(from) != std::string::npos);
  base.replace(base.find(from), from.size(), "m1.yaml");

  SECTION("no axis on a model: the base's model file") {
    const SweepSpec spec =
        WriteSweep(d, base, "  - {path: \"agents[0].position[0]\", values: [-2, -1.5]}\n");
    CHECK(SweepIdentity(spec) == Fnv1a(model, Fnv1a(base, Fnv1a(spec.text))));
  }
  SECTION("an axis naming another model file: both, in path order") {
    const SweepSpec spec = WriteSweep(
        d, base, "  - {path: \"agents[0].actuation.model\", values: [m1.yaml, m2.yaml]}\n");
    const std::string m2 = Read(d + "/m2.yaml");
    CHECK(SweepIdentity(spec) == Fnv1a(m2, Fnv1a(model, Fnv1a(base, Fnv1a(spec.text)))));
    // A changed model file is another sweep.
    const std::uint64_t before = SweepIdentity(spec);
    std::ofstream(d + "/m2.yaml") << model << "# changed\n";
    CHECK(SweepIdentity(spec) != before);
  }
  SECTION("the model of a point reached only through the combination of two axes") {
    // Point (first_order, -) reads no file; (linear, m2) does: every point counts.
    const SweepSpec spec = WriteSweep(
        d, base,
        "  - {path: \"agents[0].actuation\", values: [{type: first_order, tau: [0.3, 0.3]}, "
        "{type: linear, model: m2.yaml}]}\n"
        "  - {path: \"agents[0].position[0]\", values: [-2, -1.5]}\n");
    const std::string m2 = Read(d + "/m2.yaml");
    CHECK(SweepIdentity(spec) == Fnv1a(m2, Fnv1a(base, Fnv1a(spec.text))));
  }
  std::system(("rm -rf " + d).c_str());
}

TEST_CASE("A sweep's runs are built from the base text it was fingerprinted with",
          "[sweep][sweep_engine]") {
  const std::string d = TempDir();
  const SweepSpec spec =
      WriteSweep(d, FixtureBase(), "  - {path: \"agents[0].position[0]\", values: [-1.2, -1.1]}\n");
  const std::vector<std::string> filters = SweepFilters(spec);
  REQUIRE(filters == std::vector<std::string>{"rp", "rprf"});
  const RunRecord first = ExecuteRun(spec, filters, 3);
  REQUIRE(first.status == RunStatus::kCompleted);
  CHECK(first.point == 1);
  CHECK(first.filter == 1);
  CHECK(first.seed == PointSeed(4, 1));
  CHECK(first.params == std::vector<std::string>{"-1.1"});
  // The file changes (here: becomes unreadable YAML) after the sweep was
  // loaded: the run still sees the text of its identity.
  std::ofstream(d + "/base.yaml") << "name: [unclosed\n";
  const RunRecord again = ExecuteRun(spec, filters, 3);
  REQUIRE(again.status == RunStatus::kCompleted);
  CHECK(Number(again, "min_distance") == Number(first, "min_distance"));
  // A scenario the loader refuses is a bad_input record, not an exception.
  SweepSpec bad = spec;
  bad.base_text = "name: [unclosed\n";
  const RunRecord refused = ExecuteRun(bad, filters, 0);
  CHECK(refused.status == RunStatus::kBadInput);
  CHECK(refused.message.find("base.yaml") != std::string::npos);
  std::system(("rm -rf " + d).c_str());
}

TEST_CASE("ExecuteSweep returns every record and resumes from its journal",
          "[sweep][sweep_engine]") {
  const std::string d = TempDir();
  const SweepSpec spec = WriteSweep(
      d, FixtureBase(), "  - {path: \"agents[0].position[0]\", values: [-1.3, -1.2, -1.1]}\n");
  SweepRunOptions opt;
  opt.output = d + "/out.h5";
  std::vector<std::string> reports;
  opt.report = [&reports](const std::string& line) { reports.push_back(line); };
  SECTION("from scratch: 3 points x 2 filters, the same records as single runs") {
    const SweepResult r = ExecuteSweep(spec, opt);
    REQUIRE(r.outcome == SweepOutcome::kComplete);
    REQUIRE(r.records.size() == 6);
    CHECK(reports.empty());
    const std::vector<std::string> filters = SweepFilters(spec);
    for (long run = 0; run < 6; ++run) {
      CHECK(r.records[run].run == run);
      const RunRecord alone = ExecuteRun(spec, filters, run);
      CHECK(Number(r.records[run], "min_distance") == Number(alone, "min_distance"));
    }
    CHECK(::access((d + "/out.h5.journal").c_str(), F_OK) != 0);
    // Run again: the finished table is reused, nothing is computed.
    const SweepResult again = ExecuteSweep(spec, opt);
    CHECK(again.outcome == SweepOutcome::kComplete);
    CHECK(again.already_finished);
    CHECK(again.records.size() == 6);
  }
  SECTION("a journal holding two runs: only the other four are computed") {
    const std::vector<std::string> filters = SweepFilters(spec);
    const SweepHeader h = MakeSweepHeader(spec, filters, Shard());
    std::ofstream(opt.output + ".journal") << HeaderLine(h) << "\n"
                                           << RecordLine(ExecuteRun(spec, filters, 0)) << "\n"
                                           << RecordLine(ExecuteRun(spec, filters, 4)) << "\n";
    long calls_total = -1, present_at_start = -1;
    opt.progress = [&](long present, long total, long completed_now, double) {
      calls_total = total;
      if (present_at_start < 0) present_at_start = present - completed_now;
    };
    const SweepResult r = ExecuteSweep(spec, opt);
    REQUIRE(r.outcome == SweepOutcome::kComplete);
    CHECK(r.records.size() == 6);
    if (calls_total >= 0) {
      CHECK(calls_total == 6);
      CHECK(present_at_start == 2);
    }
  }
  SECTION("another sweep's journal is refused") {
    std::ofstream(opt.output + ".journal")
        << R"({"safeqp_sweep":1,"fingerprint":"0000000000000000","shard":"1/1","runs":6,)"
        << R"("filters":["rp","rprf"],"parameters":[],"sweep_text":"","base_text":"",)"
        << R"("base_sets":[]})"
        << "\n";
    const SweepResult r = ExecuteSweep(spec, opt);
    CHECK(r.outcome == SweepOutcome::kBadInput);
    REQUIRE(reports.size() == 1);
    CHECK(reports[0].find("different sweep") != std::string::npos);
  }
  SECTION("bad options are refused before any run") {
    opt.threads = 0;
    CHECK(ExecuteSweep(spec, opt).outcome == SweepOutcome::kBadInput);
    CHECK(::access((d + "/out.h5.journal").c_str(), F_OK) != 0);
  }
  std::system(("rm -rf " + d).c_str());
}

TEST_CASE("A run kept in memory is written as the trace a sink fed during the run writes",
          "[trace][sweep_engine]") {
  const std::string d = TempDir();
  LoadResult r = LoadScenarioString(FixtureBase());
  REQUIRE(r.ok());
  const Scenario& s = r.scenario;
  const FilterParams& fp = s.filters[1];
  const std::unique_ptr<SafetyFilter> filter = SafetyFilter::Create(fp, s.dimension);
  const SimWorld world = s.BuildWorld();
  TraceWriterOptions options;
  options.output = s.output;
  {
    H5Writer direct(d + "/direct.h5");
    H5TraceSink sink(&direct, fp, options);
    Simulate(world, *filter, s.simulation, &sink);
    REQUIRE(direct.Commit());
  }
  {
    H5Writer replayed(d + "/replayed.h5");
    MemorySink memory;
    const RunSummary sum = Simulate(world, *filter, s.simulation, &memory);
    CHECK(WriteMemoryTrace(&replayed, fp, options, memory, sum));
    REQUIRE(replayed.Commit());
  }
  const H5Reader a(d + "/direct.h5"), b(d + "/replayed.h5");
  REQUIRE(a.ok());
  REQUIRE(b.ok());
  const std::string group = "/" + fp.name;
  const std::vector<std::string> members = a.Members(group);
  REQUIRE(members.size() >= 8);
  CHECK(b.Members(group) == members);
  for (const std::string& m : members) {
    INFO(m);
    std::vector<double> x, y;
    std::vector<std::uint64_t> dx, dy;
    REQUIRE(a.ReadDataset(group + "/" + m, &x, &dx));
    REQUIRE(b.ReadDataset(group + "/" + m, &y, &dy));
    CHECK(dx == dy);
    CHECK(x.size() == y.size());
    bool same = x.size() == y.size();
    for (std::size_t k = 0; same && k < x.size(); ++k) {
      same = x[k] == y[k] || (std::isnan(x[k]) && std::isnan(y[k]));
    }
    CHECK(same);
  }
  CHECK(b.AttrNames(group) == a.AttrNames(group));
  std::system(("rm -rf " + d).c_str());
}
