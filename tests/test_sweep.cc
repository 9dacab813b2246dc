// Sweeps: enumeration and seeds (core/sweep.h), the sweep loader's errors, and
// the sweep/merge commands end to end (same table for any -j, for shards
// merged, after a SIGKILL and resume; failing runs recorded; bad input exit 2).
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <thread>

#include "safeqp/core/sweep.h"
#include "safeqp/io/results_table.h"
#include "safeqp/io/sweep_loader.h"

namespace {

const std::string kDir = std::string(SAFEQP_SOURCE_DIR) + "/tests/fixtures/sweep/";

std::string TempDir() {
  char tmpl[] = "/tmp/safeqp_sweep_test_XXXXXX";
  const char* d = ::mkdtemp(tmpl);
  REQUIRE(d != nullptr);
  return d;
}

/// Runs the safeqp binary with `args`; returns the exit code, stderr in *err.
int Safeqp(const std::string& args, std::string* err = nullptr) {
  const std::string errfile = "/tmp/safeqp_sweep_test_err_" + std::to_string(::getpid());
  const std::string cmd = std::string(SAFEQP_BINARY) + " " + args + " > /dev/null 2> " + errfile;
  const int status = std::system(cmd.c_str());
  if (err != nullptr) {
    std::ifstream f(errfile);
    std::stringstream ss;
    ss << f.rdbuf();
    *err = ss.str();
  }
  std::remove(errfile.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string Journal(const std::string& results) {
  std::string journal, error;
  bool complete = false;
  REQUIRE(safeqp::ReadResultsJournal(results, &journal, &complete, &error));
  CHECK(complete);
  return journal;
}

std::vector<safeqp::RunRecord> Records(const std::string& results) {
  safeqp::SweepHeader h;
  std::vector<safeqp::RunRecord> recs;
  std::size_t good = 0;
  std::string error;
  REQUIRE(safeqp::ParseJournal(Journal(results), &h, &recs, &good, &error));
  return recs;
}

double Number(const safeqp::RunRecord& r, const std::string& name) {
  for (const auto& x : r.numbers) {
    if (x.first == name) return x.second;
  }
  return std::nan("");
}

}  // namespace

TEST_CASE("Sweep points enumerate the grid with the last axis fastest", "[sweep]") {
  safeqp::SweepSpec s;
  s.axes.push_back({{"a"}, {{"1", "2", "3"}}});
  s.axes.push_back({{"b", "c"}, {{"x", "y"}, {"u", "v"}}});
  REQUIRE(s.NumPoints() == 6);
  CHECK(s.Overrides(0) == std::vector<std::string>{"a=1", "b=x", "c=u"});
  CHECK(s.Overrides(1) == std::vector<std::string>{"a=1", "b=y", "c=v"});
  CHECK(s.Overrides(5) == std::vector<std::string>{"a=3", "b=y", "c=v"});
  CHECK(s.ParameterPaths() == std::vector<std::string>{"a", "b", "c"});
}

TEST_CASE("Random sweep samples follow their distributions and depend only on seed and sample",
          "[sweep]") {
  safeqp::SweepSpec s;
  s.seed = 11;
  s.random_count = 4000;
  s.random.push_back({"u", safeqp::RandomParam::Kind::kUniform, 2.0, 5.0});
  s.random.push_back({"n", safeqp::RandomParam::Kind::kNormal, 1.0, 0.5});
  s.random.push_back({"l", safeqp::RandomParam::Kind::kLogUniform, 1.0, 100.0});
  double su = 0, sn = 0, sn2 = 0, sl = 0;
  for (long k = 0; k < s.random_count; ++k) {
    const auto o = s.Overrides(k);
    const double u = std::stod(o[0].substr(2)), n = std::stod(o[1].substr(2)),
                 l = std::stod(o[2].substr(2));
    REQUIRE(u >= 2.0);
    REQUIRE(u <= 5.0);
    REQUIRE(l >= 1.0);
    REQUIRE(l <= 100.0);
    su += u;
    sn += n;
    sn2 += n * n;
    sl += std::log10(l);
  }
  const double N = static_cast<double>(s.random_count);
  // Standard errors: uniform mean 0.87/sqrt(N) ~ 0.014, normal 0.5/sqrt(N) ~ 0.008.
  CHECK(su / N == Approx(3.5).margin(0.06));
  CHECK(sn / N == Approx(1.0).margin(0.04));
  CHECK(std::sqrt(sn2 / N - (sn / N) * (sn / N)) == Approx(0.5).margin(0.03));
  CHECK(sl / N == Approx(1.0).margin(0.05));  // log10 uniform on [0, 2].
  // A sample does not depend on what else the sweep holds.
  safeqp::SweepSpec t = s;
  t.axes.push_back({{"a"}, {{"1", "2"}}});
  CHECK(t.Overrides(1 * s.random_count + 7).back() == s.Overrides(7).back());
}

TEST_CASE("Point seeds are deterministic, distinct and within the scenario's seed range",
          "[sweep]") {
  std::vector<std::uint64_t> seeds;
  for (long p = 0; p < 1000; ++p) {
    const std::uint64_t s = safeqp::PointSeed(5, p);
    CHECK(s == safeqp::PointSeed(5, p));
    CHECK(s < (1ULL << 31));
    seeds.push_back(s);
  }
  std::sort(seeds.begin(), seeds.end());
  CHECK(std::unique(seeds.begin(), seeds.end()) == seeds.end());
  CHECK(safeqp::PointSeed(5, 0) != safeqp::PointSeed(6, 0));
}

TEST_CASE("Quantile interpolates linearly and ignores NaN", "[sweep]") {
  CHECK(safeqp::Quantile({4, 1, 3, 2}, 0.0) == 1.0);
  CHECK(safeqp::Quantile({4, 1, 3, 2}, 1.0) == 4.0);
  CHECK(safeqp::Quantile({4, 1, 3, 2}, 0.5) == 2.5);
  CHECK(safeqp::Quantile({1, std::nan(""), 3}, 0.5) == 2.0);
  CHECK(std::isnan(safeqp::Quantile({}, 0.5)));
}

TEST_CASE("Sweep files with defects are refused with file, line and field", "[sweep]") {
  struct Case {
    const char* file;
    int line;
    const char* path;
    const char* words;
  };
  const Case cases[] = {
      {"bad_path.yaml", 3, "agents[0].positon", "unknown key 'positon'"},
      {"bad_empty.yaml", 3, "axes[0].values", "non-empty"},
      {"bad_zip.yaml", 5, "axes[0].zip[1]", "equal lengths"},
      {"bad_key.yaml", 2, "axis", "unknown key 'axis'"},
  };
  for (const Case& c : cases) {
    INFO(c.file);
    const safeqp::SweepLoadResult r = safeqp::LoadSweepFile(kDir + c.file);
    REQUIRE_FALSE(r.ok());
    CHECK(r.errors[0].file == kDir + c.file);
    CHECK(r.errors[0].line == c.line);
    CHECK(r.errors[0].path == c.path);
    CHECK(r.errors[0].message.find(c.words) != std::string::npos);
  }
}

TEST_CASE("sweep gives the same table for any -j, and merged shards equal a single run",
          "[sweep][cli]") {
  const std::string d = TempDir();
  REQUIRE(Safeqp("sweep " + kDir + "grid.yaml -q -j 1 -o " + d + "/j1.h5") == 0);
  REQUIRE(Safeqp("sweep " + kDir + "grid.yaml -q -j 2 -o " + d + "/j2.h5 --csv " + d + "/j2.csv") ==
          0);
  const std::string one = Journal(d + "/j1.h5");
  CHECK(one == Journal(d + "/j2.h5"));
  const auto recs = Records(d + "/j1.h5");
  REQUIRE(recs.size() == 24);
  for (std::size_t i = 0; i < recs.size(); ++i) {
    CHECK(recs[i].run == static_cast<long>(i));
    CHECK(recs[i].status == safeqp::RunStatus::kCompleted);
    // Both filters of a point share its seed (same actuation uncertainty).
    CHECK(recs[i].seed == safeqp::PointSeed(3, recs[i].point));
  }
  for (int k = 1; k <= 3; ++k) {
    REQUIRE(Safeqp("sweep " + kDir + "grid.yaml -q --shard " + std::to_string(k) + "/3 -o " + d +
                   "/s" + std::to_string(k) + ".h5") == 0);
  }
  REQUIRE(Safeqp("merge " + d + "/s3.h5 " + d + "/s1.h5 " + d + "/s2.h5 -o " + d + "/m.h5") == 0);
  CHECK(Journal(d + "/m.h5") == one);
  std::ifstream csv(d + "/j2.csv");
  std::string header;
  std::getline(csv, header);
  CHECK(header.rfind("run,point,filter,seed,", 0) == 0);
  CHECK(header.find("min_distance") != std::string::npos);
  std::system(("rm -rf " + d).c_str());
}

TEST_CASE("sweep resumes after SIGKILL and never recomputes a finished sweep", "[sweep][cli]") {
  const std::string d = TempDir();
  REQUIRE(Safeqp("sweep " + kDir + "resume.yaml -q -o " + d + "/full.h5") == 0);
  // Kill a run part-way through; keep the journal it left.
  const pid_t pid = ::fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    const std::string out = d + "/r.h5";
    const std::string sweep = kDir + "resume.yaml";
    ::execl(SAFEQP_BINARY, SAFEQP_BINARY, "sweep", sweep.c_str(), "-q", "-j", "1", "-o",
            out.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  // Wait until some runs are in the journal (header + at least 3 records), then kill.
  for (int waited = 0; waited < 20000; waited += 5) {
    std::ifstream j(d + "/r.h5.journal");
    const std::string text((std::istreambuf_iterator<char>(j)), std::istreambuf_iterator<char>());
    if (std::count(text.begin(), text.end(), '\n') >= 4) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  REQUIRE(WIFSIGNALED(status));
  REQUIRE(::access((d + "/r.h5").c_str(), F_OK) != 0);  // Killed before it finished.
  // Simulate a torn last line as well: a partial record without newline.
  {
    std::ofstream j(d + "/r.h5.journal", std::ios::app);
    j << "{\"run\":3,\"point\":1,\"fil";
  }
  REQUIRE(Safeqp("sweep " + kDir + "resume.yaml -q -o " + d + "/r.h5") == 0);
  CHECK(Journal(d + "/r.h5") == Journal(d + "/full.h5"));
  CHECK(::access((d + "/r.h5.journal").c_str(), F_OK) != 0);
  // A finished sweep: nothing is recomputed, the file is left as it is.
  std::string err;
  const std::string before = Journal(d + "/r.h5");
  REQUIRE(Safeqp("sweep " + kDir + "resume.yaml -o " + d + "/r.h5", &err) == 0);
  CHECK(Journal(d + "/r.h5") == before);
  // Another sweep may not reuse the file.
  CHECK(Safeqp("sweep " + kDir + "other.yaml -q -o " + d + "/r.h5", &err) == 2);
  CHECK(err.find("different sweep") != std::string::npos);
  std::system(("rm -rf " + d).c_str());
}

TEST_CASE("A failing run is recorded with its status and message and the sweep goes on",
          "[sweep][cli]") {
  const std::string d = TempDir();
  std::string err;
  CHECK(Safeqp("sweep " + kDir + "bad_np.yaml -q -o " + d + "/b.h5", &err) == 1);
  CHECK(err.find("1 run(s) did not complete") != std::string::npos);
  const auto recs = Records(d + "/b.h5");
  REQUIRE(recs.size() == 3);
  CHECK(recs[0].status == safeqp::RunStatus::kCompleted);
  CHECK(recs[1].status == safeqp::RunStatus::kBadInput);
  CHECK(recs[1].message.find("n_p") != std::string::npos);
  CHECK(recs[2].status == safeqp::RunStatus::kCompleted);
  CHECK(Number(recs[2], "min_distance") > 0.0);
  std::system(("rm -rf " + d).c_str());
}

TEST_CASE("sweep and merge refuse bad shard specs and mixed sweeps with exit code 2",
          "[sweep][cli]") {
  const std::string d = TempDir();
  std::string err;
  for (const char* spec : {"0/3", "4/3", "1/0", "x", "1/2/3"}) {
    INFO(spec);
    CHECK(
        Safeqp("sweep " + kDir + "grid.yaml -q --shard " + std::string(spec) + " -o " + d + "/x.h5",
               &err) == 2);
    CHECK(err.find("--shard") != std::string::npos);
  }
  REQUIRE(Safeqp("sweep " + kDir + "grid.yaml -q --shard 1/2 -o " + d + "/a.h5") == 0);
  REQUIRE(Safeqp("sweep " + kDir + "other.yaml -q --shard 2/2 -o " + d + "/b.h5") == 0);
  CHECK(Safeqp("merge " + d + "/a.h5 " + d + "/b.h5 -o " + d + "/m.h5", &err) == 2);
  CHECK(err.find("different sweep") != std::string::npos);
  CHECK(Safeqp("merge " + d + "/a.h5 " + d + "/a.h5 -o " + d + "/m.h5", &err) == 2);
  CHECK(err.find("given twice") != std::string::npos);
  std::system(("rm -rf " + d).c_str());
}

TEST_CASE("A changed actuation model file makes the results file a different sweep",
          "[sweep][cli]") {
  const std::string d = TempDir();
  const std::string src = std::string(SAFEQP_SOURCE_DIR) + "/scenarios/";
  for (const char* m : {"m", "m2", "m3"}) {
    REQUIRE(std::system(("cp " + src + "models/crazyflie.yaml " + d + "/" + m + ".yaml").c_str()) ==
            0);
  }
  {
    std::ifstream in(src + "paper/sec6b.yaml");
    std::stringstream text;
    text << in.rdbuf();
    std::string s = text.str();
    const std::string from = "../models/crazyflie.yaml";
    REQUIRE(s.find(from) != std::string::npos);
    s.replace(s.find(from), from.size(), "m.yaml");
    std::ofstream(d + "/base.yaml") << s;
  }
  // The model named by the base scenario, and one set by an axis.
  std::ofstream(d + "/s1.yaml")
      << "base: base.yaml\naxes:\n  - {path: simulation.duration, values: [0.05]}\n";
  std::ofstream(d + "/s2.yaml")
      << "base: base.yaml\naxes:\n  - {path: \"agents[0].actuation.model\", values: [\"" << d
      << "/m2.yaml\"]}\n  - {path: simulation.duration, values: [0.05]}\n";
  // ... and one that replaces the whole actuation mapping.
  std::ofstream(d + "/s3.yaml")
      << "base: base.yaml\naxes:\n  - {path: \"agents[0].actuation\", values: "
      << "[{type: linear, model: \"" << d << "/m3.yaml\"}]}\n"
      << "  - {path: simulation.duration, values: [0.05]}\n";
  for (const char* sweep : {"s1", "s2", "s3"}) {
    INFO(sweep);
    const std::string args = "sweep " + d + "/" + sweep + ".yaml -q -o " + d + "/" + sweep + ".h5";
    REQUIRE(Safeqp(args) == 0);
    std::string err;
    CHECK(Safeqp(args, &err) == 0);  // Finished, unchanged: nothing to do.
    // Re-identified (here: one coefficient changed) -> not the same sweep.
    const std::string name(sweep);
    const std::string model = d + (name == "s1"   ? "/m.yaml"
                                   : name == "s2" ? "/m2.yaml"
                                                  : "/m3.yaml");
    REQUIRE(std::system(("sed -i 's/-1.58,  2.92/-1.59,  2.92/' " + model).c_str()) == 0);
    CHECK(Safeqp(args, &err) == 2);
    CHECK(err.find("different sweep") != std::string::npos);
  }
  std::system(("rm -rf " + d).c_str());
}

TEST_CASE("Journal records keep their run status; an unknown status ends the journal there",
          "[sweep]") {
  safeqp::SweepHeader h;
  h.fingerprint = "f";
  h.filters = {"rp"};
  std::string text = safeqp::HeaderLine(h) + "\n";
  std::vector<safeqp::RunStatus> statuses;
  for (const auto& e : safeqp::RunStatusNames()) {
    safeqp::RunRecord r;
    r.run = static_cast<long>(statuses.size());
    r.status = e.value;
    const std::string line = safeqp::RecordLine(r);
    CHECK_THAT(line, Catch::Matchers::Contains(std::string("\"status\":\"") + e.name + "\""));
    text += line + "\n";
    statuses.push_back(e.value);
  }
  const std::size_t known = text.size();
  safeqp::RunRecord bad;
  bad.run = 99;
  std::string line = safeqp::RecordLine(bad);
  line.replace(line.find("\"completed\""), 11, "\"finished\"");
  text += line + "\n";
  safeqp::SweepHeader h2;
  std::vector<safeqp::RunRecord> recs;
  std::size_t good = 0;
  std::string error;
  REQUIRE(safeqp::ParseJournal(text, &h2, &recs, &good, &error));
  REQUIRE(recs.size() == statuses.size());
  for (std::size_t i = 0; i < recs.size(); ++i) CHECK(recs[i].status == statuses[i]);
  CHECK(good == known);
}
