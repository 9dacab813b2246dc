// safeqp bench [-o RESULT.json] [--compare BASELINE.json | --against OTHER_SAFEQP]
//              [--threshold 0.10] [--resolution 0.03] [--confidence 0.95]
//              [--rounds N] [--scenarios DIR] [--only NAME]...
//
// The regression benchmark suite (cases: bench_suite.cc). Each case is set
// up, runs one untimed round, then many short timed rounds of a fixed amount
// of work (`--rounds`, default per case: 20 for the micro-benchmarks, 15 for
// the simulations, 8 for the sweeps, 6 for the scale cases). A round is timed
// in CPU time (bench_suite.h), which load on the machine does not inflate;
// wall time is recorded beside it. Reported per case: the median, min and max
// per operation, the median wall time, every round's figure.
//
// Comparison (robust_stats.h): the ratio this / reference is the
// Hodges-Lehmann estimate on the log scale with a distribution-free interval
// at `--confidence`, and one verdict: faster, slower, same, or too noisy to
// tell (Classify: never slower or faster when the interval contains 1, nor
// when it clears 1 by less than `--resolution`). The exit code is 1 only for
// a confident regression beyond `--threshold` (the whole interval above
// 1 + threshold), 0 otherwise, 2 on bad input.
//
//   --against OTHER  OTHER and this binary each run as a worker process (the
//                    hidden `bench --worker`, a line protocol on stdin/stdout: one
//                    JSON hello line with the suite version and the builds, then
//                    "setup NAME" / "round" / "pin CPU" / "unpin" / "quit", one JSON line per
//                    answer).
//                    The rounds alternate OTHER, this, this, OTHER, ... on the same
//                    inputs (the same --scenarios for both), so both see the same
//                    load; one-thread cases run on one CPU for both (sched_setaffinity);
//                    pair i is round i of each and the interval is the paired
//                    (signed-rank) one. Exit 2 when OTHER is not a safeqp
//                    of the same suite version, or crashes or stops answering.
//   --compare BASE   a result written by -o: the unpaired (rank-sum) interval
//                    between its rounds and this run's. Exit 2 when it is of
//                    another suite version; notes when it came from another
//                    machine (CPU model, cores, host) or another build (compiler,
//                    flags, commit).
//
// The JSON (-o) holds the machine (CPU model, cores, host name, load average
// before and after), the build (compiler, build type and flags, commit at
// build time), the statistics' settings and, per case, every round.
#include <limits.h>
#include <sched.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <thread>

#include "bench_suite.h"
#include "commands.h"
#include "common.h"
#include "safeqp/core/robust_stats.h"
#include "safeqp/core/version.h"
#include "safeqp/io/yaml_guard.h"  // ReadInputText
#include "safeqp_build_commit.h"
#include "subprocess.h"

#ifndef SAFEQP_BUILD_TYPE
#define SAFEQP_BUILD_TYPE "unknown"
#endif
#ifndef SAFEQP_BUILD_FLAGS
#define SAFEQP_BUILD_FLAGS "unknown"
#endif

namespace safeqp::app {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct BenchOptions {
  std::string output;
  std::string compare;
  std::string against;
  double threshold = 0.10;
  double resolution = 0.03;
  double confidence = 0.95;
  int rounds = 0;
  std::string scenarios = DataDir() + "/scenarios";
  std::vector<std::string> only;
  bool worker = false;
};

std::string HostName() {
  char buf[HOST_NAME_MAX + 1] = {};
  if (::gethostname(buf, sizeof buf - 1) != 0) return "unknown";
  return buf;
}

Json FiguresJson(const Figures& f) {
  Json j = Json::object();
  for (const auto& [name, value] : f) j[name] = value;
  return j;
}

Json MachineJson(const std::array<double, 3>& before, const std::array<double, 3>& after) {
  return {{"cpu", CpuModel()},
          {"cores", std::thread::hardware_concurrency()},
          {"host", HostName()},
          {"load_average_before", before},
          {"load_average_after", after}};
}

Json BuildJson() {
#ifdef NDEBUG
  const bool assertions = false;
#else
  const bool assertions = true;
#endif
  return {{"safeqp_version", kVersion},      {"compiler", std::string("GCC ") + __VERSION__},
          {"build_type", SAFEQP_BUILD_TYPE}, {"flags", SAFEQP_BUILD_FLAGS},
          {"assertions", assertions},        {"commit", kBuildCommit}};
}

/// Member `key` of an object; null when `j` is no object or lacks it.
const Json& Member(const Json& j, const char* key) {
  static const Json kNull;
  if (!j.is_object()) return kNull;
  const auto it = j.find(key);
  return it == j.end() ? kNull : *it;
}

/// A number, NaN for anything else (null: how NumberText writes NaN).
double Num(const Json& n) { return n.is_number() ? n.get<double>() : kNaN; }

/// A scalar as text (a number as NumberText writes it); "" for null, arrays and objects.
std::string Str(const Json& n) {
  if (n.is_string()) return n.get<std::string>();
  if (n.is_number_float()) return NumberText(n.get<double>());
  if (n.is_number() || n.is_boolean()) return n.dump();
  return "";
}

Figures ParseFigures(const Json& n) {
  Figures f;
  if (!n.is_object()) return f;
  for (const auto& [name, value] : n.items()) f.emplace_back(name, Num(value));
  return f;
}

/// Runs the rounds of one case at a time: this process, or a worker.
class Runner {
 public:
  virtual ~Runner() = default;
  /// Sets up `name` and runs its untimed round; the set-up figures, or
  /// nullopt with *error.
  virtual std::optional<Figures> Setup(const std::string& name, std::string* error) = 0;
  virtual std::optional<BenchRound> Round(std::string* error) = 0;
  /// Runs the next rounds on CPU `cpu` only (cpu < 0: on every CPU).
  virtual bool Pin(int /*cpu*/, std::string* /*error*/) { return true; }
};

class LocalRunner final : public Runner {
 public:
  explicit LocalRunner(std::vector<BenchCase> suite) : suite_(std::move(suite)) {}
  std::optional<Figures> Setup(const std::string& name, std::string* error) override {
    current_.reset();
    for (const BenchCase& c : suite_) {
      if (c.name != name) continue;
      current_ = c.setup(error);
      if (!current_) return std::nullopt;
      current_->round();  // Untimed.
      return current_->extra;
    }
    *error = "no benchmark " + name;
    return std::nullopt;
  }
  std::optional<BenchRound> Round(std::string* error) override {
    if (!current_) {
      *error = "no benchmark set up";
      return std::nullopt;
    }
    return current_->round();
  }

 private:
  std::vector<BenchCase> suite_;
  std::optional<PreparedCase> current_;
};

/// The hello line of a worker.
struct WorkerInfo {
  int suite = 0;
  Json build;  ///< Its "build" object.
  std::string commit, flags;
  std::vector<std::string> names;
};

class RemoteRunner final : public Runner {
 public:
  explicit RemoteRunner(std::string binary) : binary_(std::move(binary)) {}
  /// Starts the worker and reads its hello; false with *error.
  bool Start(const std::string& scenarios, WorkerInfo* info, std::string* error) {
    if (!process_.Start(binary_, {"bench", "--worker", "--scenarios", scenarios}, error)) {
      return false;
    }
    std::string line;
    bool timed_out = false;
    const std::string what = binary_ + ": not a safeqp whose `bench --worker` runs suite " +
                             std::to_string(kBenchSuiteVersion);
    if (!process_.ReadLine(&line, 120, &timed_out)) {
      *error = what + " (" + (timed_out ? "no answer in 120 s" : process_.EndStatus()) +
               " before its first line)";
      return false;
    }
    try {
      const std::optional<Json> h = ParseJson(line);
      if (!h || !Member(*h, "safeqp_bench_worker").is_number_integer()) {
        throw std::runtime_error("no hello");
      }
      info->suite = h->at("safeqp_bench_worker").get<int>();
      info->build = Member(*h, "build").is_object() ? h->at("build") : Json::object();
      info->commit = Str(Member(info->build, "commit"));
      info->flags = Str(Member(info->build, "flags"));
      for (const Json& b : Member(*h, "benchmarks")) info->names.push_back(b.get<std::string>());
    } catch (const std::exception&) {
      *error = what + " (its first line: \"" + line.substr(0, 120) + "\")";
      return false;
    }
    if (info->suite != kBenchSuiteVersion) {
      *error = binary_ + ": its benchmark suite is version " + std::to_string(info->suite) +
               ", this safeqp's is " + std::to_string(kBenchSuiteVersion) +
               ": their timings are not comparable";
      return false;
    }
    return true;
  }
  std::optional<Figures> Setup(const std::string& name, std::string* error) override {
    const std::optional<Json> r = Ask("setup " + name, "setting up " + name, error);
    if (!r) return std::nullopt;
    return ParseFigures(Member(*r, "extra"));
  }
  bool Pin(int cpu, std::string* error) override {
    return Ask(cpu < 0 ? std::string("unpin") : "pin " + std::to_string(cpu), "pinning", error)
        .has_value();
  }
  std::optional<BenchRound> Round(std::string* error) override {
    const std::optional<Json> r = Ask("round", "a round", error);
    if (!r) return std::nullopt;
    if (!Member(*r, "ops").is_number_integer()) {
      *error = binary_ + ": unreadable answer while a round: no \"ops\" count";
      return std::nullopt;
    }
    BenchRound b;
    b.cpu = Num(Member(*r, "cpu"));
    b.wall = Num(Member(*r, "wall"));
    b.ops = r->at("ops").get<long>();
    b.extra = ParseFigures(Member(*r, "extra"));
    return b;
  }

 private:
  std::optional<Json> Ask(const std::string& command, const std::string& doing,
                          std::string* error) {
    std::string line;
    bool timed_out = false;
    if (!process_.Send(command) || !process_.ReadLine(&line, 1800, &timed_out)) {
      *error = binary_ + ": " + (timed_out ? "no answer in 1800 s" : process_.EndStatus()) +
               " while " + doing;
      if (timed_out) process_.EndStatus();
      return std::nullopt;
    }
    std::optional<Json> n = ParseJson(line);
    if (!n || !n->is_object()) {
      *error = binary_ + ": unreadable answer while " + doing + ": \"" + line.substr(0, 120) + "\"";
      return std::nullopt;
    }
    if (n->contains("error")) {
      const Json& e = n->at("error");
      *error = binary_ + ": " + (e.is_string() ? e.get<std::string>() : DumpJson(e));
      return std::nullopt;
    }
    return n;
  }
  std::string binary_;
  LineProcess process_;
};

int RunWorker(const BenchOptions& opt) {
  LocalRunner runner(BenchSuite(opt.scenarios));
  // One JSON line per answer.
  auto answer = [](const Json& j) { std::cout << DumpJson(j, JsonLayout::kSpaced) << std::endl; };
  Json names = Json::array();
  for (const BenchCase& c : BenchSuite(opt.scenarios)) names.push_back(c.name);
  answer(
      {{"safeqp_bench_worker", kBenchSuiteVersion}, {"build", BuildJson()}, {"benchmarks", names}});
  std::string line;
  while (std::getline(std::cin, line)) {
    std::string error;
    if (line.rfind("setup ", 0) == 0) {
      const std::optional<Figures> f = runner.Setup(line.substr(6), &error);
      if (f) {
        answer({{"ok", true}, {"extra", FiguresJson(*f)}});
        continue;
      }
    } else if (line == "round") {
      const std::optional<BenchRound> r = runner.Round(&error);
      if (r) {
        answer({{"cpu", r->cpu},
                {"wall", r->wall},
                {"ops", r->ops},
                {"extra", FiguresJson(r->extra)}});
        continue;
      }
    } else if (line.rfind("pin ", 0) == 0 || line == "unpin") {
      // Threads started later inherit the calling thread's affinity.
      cpu_set_t set;
      CPU_ZERO(&set);
      const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
      if (line == "unpin") {
        for (int k = 0; k < cores; ++k) CPU_SET(k, &set);
      } else {
        CPU_SET(std::atoi(line.c_str() + 4) % cores, &set);
      }
      if (::sched_setaffinity(0, sizeof set, &set) == 0) {
        answer({{"ok", true}});
        continue;
      }
      error = std::string("sched_setaffinity: ") + std::strerror(errno);
    } else if (line == "quit") {
      return kExitOk;
    } else {
      error = "unknown command \"" + line + "\" (setup NAME, round, quit)";
    }
    answer({{"error", error}});
  }
  return kExitOk;
}

/// One case's measurement, and its comparison when there is a reference.
struct Measured {
  const BenchCase* c = nullptr;
  long ops = 0;
  std::vector<double> samples, wall;  ///< Per operation, in c->unit, per round.
  std::vector<std::vector<double>> extra_rounds;
  std::vector<std::string> extra_names;
  Figures setup;
  // The reference (--against: the other binary's rounds; --compare: the baseline's).
  bool has_ref = false;
  std::vector<double> ref;
  RatioInterval ratio;
  Verdict verdict = Verdict::kTooNoisy;
  bool regression = false;

  void Add(const BenchRound& r) {
    const double per_op = 1.0 / static_cast<double>(std::max(r.ops, 1L)) * c->scale;
    samples.push_back(r.cpu * per_op);
    wall.push_back(r.wall * per_op);
    ops = r.ops;
    for (const auto& [k, v] : r.extra) {
      auto it = std::find(extra_names.begin(), extra_names.end(), k);
      if (it == extra_names.end()) {
        extra_names.push_back(k);
        extra_rounds.emplace_back();
        it = extra_names.end() - 1;
      }
      extra_rounds[it - extra_names.begin()].push_back(v);
    }
  }
  double median() const { return Median(samples); }
  Figures ExtraMedians() const {
    Figures f = setup;
    for (std::size_t i = 0; i < extra_names.size(); ++i) {
      f.emplace_back(extra_names[i], Median(extra_rounds[i]));
    }
    return f;
  }
  double Extra(const std::string& name) const {
    for (const auto& [k, v] : ExtraMedians()) {
      if (k == name) return v;
    }
    return kNaN;
  }
};

Json MeasuredJson(const Measured& m, bool against) {
  const auto [mn, mx] = std::minmax_element(m.samples.begin(), m.samples.end());
  Json j;
  j["name"] = m.c->name;
  j["unit"] = m.c->unit;
  j["clock"] = m.c->process_clock ? "process" : "thread";
  j["threads"] = m.c->threads;
  j["rounds"] = m.samples.size();
  j["ops_per_round"] = m.ops;
  j["median"] = m.median();
  j["min"] = *mn;
  j["max"] = *mx;
  j["wall_median"] = Median(m.wall);
  j["samples"] = m.samples;
  j["wall_samples"] = m.wall;
  for (const auto& [k, v] : m.ExtraMedians()) j[k] = v;
  if (m.has_ref) {
    j["reference_median"] = Median(m.ref);
    if (against) j["reference_samples"] = m.ref;
    j["ratio"] = m.ratio.ratio;
    j["ratio_interval"] = {m.ratio.lo, m.ratio.hi};
    j["verdict"] = ToString(m.verdict);
    j["regression"] = m.regression;
  }
  return j;
}

struct Baseline {
  std::map<std::string, std::vector<double>> samples;
  std::vector<std::string> notes;  ///< How its machine and build differ from this one.
  double load = kNaN;              ///< Mean of its 1-minute load averages before and after.
};

/// Load averages further apart than this (per core) make a baseline's
/// conditions differ from this run's: shared caches, memory bandwidth and
/// sibling hyperthreads then move CPU times by tens of per cent, which the
/// unpaired interval cannot see (measured: the same code at load 3.5 vs 6.6-11
/// came out 0.70-0.78x).
constexpr double kLoadMismatchPerCore = 0.5;

/// Reads a result of `bench -o`; false with *error (bad input).
bool ReadBaseline(const std::string& path, Baseline* b, std::string* error) {
  std::string text, why;
  if (!ReadInputText(path, "bench result", &text, &why)) {
    *error = path + ": " + why;
    return false;
  }
  const std::optional<Json> parsed = ParseJson(text, &why);
  if (!parsed) {
    *error = path + ": not a safeqp bench result (" + why + ")";
    return false;
  }
  const Json& root = *parsed;
  if (!Member(root, "benchmarks").is_array()) {
    *error = path + ": not a safeqp bench result (no \"benchmarks\")";
    return false;
  }
  const Json& suite_json = Member(root, "suite");
  // Suite-1 results had no "suite" field.
  const double suite = suite_json.is_null() ? 1 : Num(suite_json);
  if (suite != kBenchSuiteVersion) {
    *error = path + ": a result of benchmark suite version " +
             (suite_json.is_null() ? std::string("1 (no \"suite\" field)") : Str(suite_json)) +
             "; this safeqp runs suite " + std::to_string(kBenchSuiteVersion) +
             " and cannot compare with it: remeasure the baseline (bench -o " + path + ")";
    return false;
  }
  try {
    for (const Json& x : root.at("benchmarks")) {
      std::vector<double> s;
      for (const Json& v : x.at("samples")) s.push_back(Num(v));
      b->samples[x.at("name").get<std::string>()] = s;
    }
  } catch (const std::exception& e) {
    *error = path + ": benchmarks: each needs a name and samples (" + e.what() + ")";
    return false;
  }
  const Json &m = Member(root, "machine"), &bu = Member(root, "build");
  auto differ = [&](const char* what, const std::string& theirs, const std::string& ours,
                    const char* kind) {
    if (theirs != ours) {
      b->notes.push_back(std::string("the baseline came from another ") + kind + ": " + what +
                         " \"" + theirs + "\" (here \"" + ours + "\")");
    }
  };
  differ("CPU", Str(Member(m, "cpu")), CpuModel(), "machine");
  differ("cores", Str(Member(m, "cores")), std::to_string(std::thread::hardware_concurrency()),
         "machine");
  differ("host", Str(Member(m, "host")), HostName(), "machine");
  differ("safeqp version", Str(Member(bu, "safeqp_version")), kVersion, "build");
  differ("compiler", Str(Member(bu, "compiler")), std::string("GCC ") + __VERSION__, "build");
  differ("build type", Str(Member(bu, "build_type")), SAFEQP_BUILD_TYPE, "build");
  differ("flags", Str(Member(bu, "flags")), SAFEQP_BUILD_FLAGS, "build");
  differ("commit", Str(Member(bu, "commit")), kBuildCommit, "build");
  auto first = [](const Json& loads) {
    return loads.is_array() && !loads.empty() ? Num(loads.front()) : kNaN;
  };
  b->load =
      0.5 * (first(Member(m, "load_average_before")) + first(Member(m, "load_average_after")));
  return true;
}

void PrintTable(const std::vector<Measured>& ms, const BenchOptions& opt, const char* ref_name) {
  const bool cmp = ref_name != nullptr;
  if (!cmp) {
    std::printf("%-22s %24s %11s %11s %11s %11s %6s\n", "benchmark", "unit", "median", "min", "max",
                "wall median", "rounds");
  } else {
    char interval[32];
    std::snprintf(interval, sizeof interval, "%g%% interval", 100 * opt.confidence);
    std::printf("%-22s %24s %11s %11s %8s %17s  %s\n", "benchmark", "unit", ref_name, "this",
                "ratio", interval, "verdict");
  }
  for (const Measured& m : ms) {
    const auto [mn, mx] = std::minmax_element(m.samples.begin(), m.samples.end());
    if (!cmp) {
      std::printf("%-22s %24s %11.4g %11.4g %11.4g %11.4g %6zu\n", m.c->name.c_str(),
                  m.c->unit.c_str(), m.median(), *mn, *mx, Median(m.wall), m.samples.size());
    } else if (!m.has_ref) {
      std::printf("%-22s %24s %11s %11.4g %8s %17s  %s\n", m.c->name.c_str(), m.c->unit.c_str(),
                  "-", m.median(), "-", "-", "(not in the reference)");
    } else {
      char interval[48];
      if (m.ratio.ok) {
        std::snprintf(interval, sizeof interval, "[%.3f, %.3f]", m.ratio.lo, m.ratio.hi);
      } else {
        std::snprintf(interval, sizeof interval, "(too few rounds)");
      }
      std::printf("%-22s %24s %11.4g %11.4g %7.3fx %17s  %s%s\n", m.c->name.c_str(),
                  m.c->unit.c_str(), Median(m.ref), m.median(), m.ratio.ratio, interval,
                  ToString(m.verdict), m.regression ? "  REGRESSION" : "");
    }
  }
}

/// Lines with the figures beyond the timings (scale cases, speed-ups).
std::vector<std::string> Notes(const std::vector<Measured>& ms) {
  std::vector<std::string> notes;
  char line[512];
  auto find = [&](const std::string& n) -> const Measured* {
    for (const Measured& m : ms) {
      if (m.c->name == n) return &m;
    }
    return nullptr;
  };
  std::vector<std::pair<double, double>> growth;  // (N, CPU s per step)
  for (const Measured& m : ms) {
    if (m.c->name.rfind("scale_", 0) != 0) continue;
    std::string s = m.c->name + ":";
    if (m.c->unit.find("agent-step") != std::string::npos) {
      std::snprintf(line, sizeof line, " %.3g agent-steps per CPU-second, %.3g per wall-second;",
                    1e9 / m.median(), 1e9 / Median(m.wall));
      s += line;
    }
    for (const auto& [k, v] : m.ExtraMedians()) {
      std::snprintf(line, sizeof line, " %s %.3g", k.c_str(), v);
      s += line;
    }
    notes.push_back(s);
    for (const int n : {128, 1000, 8192}) {
      if (m.c->name == "scale_circle" + std::to_string(n)) growth.emplace_back(n, m.median() * n);
    }
  }
  if (growth.size() >= 2) {
    // Least-squares slope of log(CPU time per step) over log N.
    double mx = 0, my = 0;
    for (const auto& [n, t] : growth) {
      mx += std::log(n) / growth.size();
      my += std::log(t) / growth.size();
    }
    double sxy = 0, sxx = 0;
    for (const auto& [n, t] : growth) {
      sxy += (std::log(n) - mx) * (std::log(t) - my);
      sxx += (std::log(n) - mx) * (std::log(n) - mx);
    }
    std::snprintf(line, sizeof line,
                  "growth exponent of CPU time per step over N = %g..%g (%zu sizes): %.3f",
                  growth.front().first, growth.back().first, growth.size(), sxy / sxx);
    notes.push_back(line);
  }
  if (const Measured* t2 = find("scale_circle1000_t2")) {
    std::snprintf(line, sizeof line,
                  "two threads at N = 1000: speed-up %.2fx CPU-normalised (one-thread CPU / the "
                  "busier thread's CPU, same round), %.2fx at this load (one-thread CPU / "
                  "two-thread wall), %.2fx wall; two-thread process CPU / one-thread CPU %.2f",
                  t2->Extra("cpu_normalised_speedup"), t2->Extra("speedup_at_this_load"),
                  t2->Extra("wall_speedup"), t2->Extra("cpu_overhead"));
    notes.push_back(line);
  }
  const Measured* j1 = find("sweep_sec6b_j1");
  const Measured* j2 = find("sweep_sec6b_j2");
  if (j1 != nullptr && j2 != nullptr) {
    // 50 independent runs split between the two jobs: with an even split each
    // thread has half the two-job CPU time.
    std::snprintf(line, sizeof line,
                  "two-job sweep: speed-up %.2fx CPU-normalised (one-job CPU / half the two-job "
                  "CPU, medians: the runs split evenly), %.2fx at this load (one-job CPU / "
                  "two-job wall), %.2fx wall; two-job CPU / one-job CPU %.2f",
                  2 * j1->median() / j2->median(), j1->median() / Median(j2->wall),
                  Median(j1->wall) / Median(j2->wall), j2->median() / j1->median());
    notes.push_back(line);
  }
  return notes;
}

std::string LoadText(const std::array<double, 3>& a) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.2f %.2f %.2f", a[0], a[1], a[2]);
  return buf;
}

std::string SelfExe() {
  char buf[PATH_MAX + 1] = {};
  const ssize_t n = ::readlink("/proc/self/exe", buf, PATH_MAX);
  return n > 0 ? std::string(buf, static_cast<std::size_t>(n)) : std::string();
}

int RunBench(const BenchOptions& opt) {
  if (opt.worker) return RunWorker(opt);
  if (opt.rounds < 0 || !(opt.threshold >= 0) || !(opt.resolution >= 0) ||
      !(opt.resolution <= opt.threshold) || !(opt.confidence > 0 && opt.confidence < 1)) {
    std::cerr << "safeqp bench: --rounds must be >= 1 (0: each case's default), --threshold >= "
                 "--resolution >= 0, 0 < --confidence < 1\n";
    return kExitBadInput;
  }
  if (!opt.compare.empty() && !opt.against.empty()) {
    std::cerr << "safeqp bench: --compare and --against exclude each other\n";
    return kExitBadInput;
  }
  const std::vector<BenchCase> suite = BenchSuite(opt.scenarios);
  for (const std::string& n : opt.only) {
    bool known = false;
    for (const BenchCase& c : suite) known = known || c.name == n;
    if (!known) {
      std::string names;
      for (const BenchCase& c : suite) names += " " + c.name;
      std::cerr << "safeqp bench: --only " << n << ": no such benchmark; choose from" << names
                << "\n";
      return kExitBadInput;
    }
  }
  Baseline baseline;
  std::string error;
  if (!opt.compare.empty() && !ReadBaseline(opt.compare, &baseline, &error)) {
    std::cerr << error << "\n";
    return kExitBadInput;
  }

  // The runners: this process, or two workers for --against.
  std::unique_ptr<Runner> test, ref;
  WorkerInfo ref_info, test_info;
  if (!opt.against.empty()) {
    ::signal(SIGPIPE, SIG_IGN);
    auto r = std::make_unique<RemoteRunner>(opt.against);
    if (!r->Start(opt.scenarios, &ref_info, &error)) {
      std::cerr << "safeqp bench --against: " << error << "\n";
      return kExitBadInput;
    }
    auto t = std::make_unique<RemoteRunner>(SelfExe());
    if (!t->Start(opt.scenarios, &test_info, &error)) {
      std::cerr << "safeqp bench: cannot start this binary as a worker: " << error << "\n";
      return kExitRunFailed;
    }
    ref = std::move(r);
    test = std::move(t);
  } else {
    test = std::make_unique<LocalRunner>(suite);
  }

  const std::array<double, 3> load_before = LoadAverages();
  const int pin_cpu = std::max(::sched_getcpu(), 0);
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const double load_now = LoadAverages()[0];
  const bool load_mismatch = !opt.compare.empty() &&
                             !(std::fabs(load_now - baseline.load) <= kLoadMismatchPerCore * cores);
  if (load_mismatch) {
    char note[320];
    std::snprintf(note, sizeof note,
                  "the baseline was measured at load average %.1f, this run starts at %.1f "
                  "(%d cores): CPU times move with load, so no case is called faster or slower "
                  "(use --against OTHER_BINARY for a verdict load cannot move)",
                  baseline.load, load_now, cores);
    baseline.notes.push_back(note);
  }
  std::vector<Measured> results;
  for (const BenchCase& c : suite) {
    if (!opt.only.empty() &&
        std::find(opt.only.begin(), opt.only.end(), c.name) == opt.only.end()) {
      continue;
    }
    Measured m;
    m.c = &c;
    const int rounds = opt.rounds > 0 ? opt.rounds : c.rounds;
    const bool paired = ref != nullptr && std::find(ref_info.names.begin(), ref_info.names.end(),
                                                    c.name) != ref_info.names.end();
    // With --against, both workers run a one-thread case on the same CPU (they
    // take turns, never overlap), so a CPU that is slower for a while (another
    // virtual machine's load on its core) cannot favour one of them.
    if (ref != nullptr) {
      const int cpu = c.threads == 1 ? pin_cpu : -1;
      if (!test->Pin(cpu, &error) || (paired && !ref->Pin(cpu, &error))) {
        std::cerr << "safeqp bench --against: " << error << "\n";
        return kExitBadInput;
      }
    }
    std::optional<Figures> setup = test->Setup(c.name, &error);
    if (!setup) {
      std::cerr << "safeqp bench: " << c.name << ": " << error << "\n";
      return kExitBadInput;
    }
    m.setup = *setup;
    Measured other;
    other.c = &c;
    if (paired && !ref->Setup(c.name, &error)) {
      std::cerr << "safeqp bench --against: " << error << "\n";
      return kExitBadInput;
    }
    for (int r = 0; r < rounds; ++r) {
      // Order within the pair alternates (ref, this, this, ref, ...).
      for (int side = 0; side < 2; ++side) {
        const bool ref_turn = paired && ((r % 2 == 0) == (side == 0));
        if (!paired && side == 1) break;
        Runner* runner = ref_turn ? ref.get() : test.get();
        const std::optional<BenchRound> b = runner->Round(&error);
        if (!b) {
          std::cerr << "safeqp bench" << (ref_turn ? " --against: " : ": ") << error << "\n";
          return ref_turn ? kExitBadInput : kExitRunFailed;
        }
        (ref_turn ? other : m).Add(*b);
      }
    }
    if (paired) {
      m.has_ref = true;
      m.ref = other.samples;
      m.ratio = PairedRatioInterval(m.ref, m.samples, opt.confidence);
    } else if (const auto b = baseline.samples.find(c.name); b != baseline.samples.end()) {
      m.has_ref = true;
      m.ref = b->second;
      m.ratio = UnpairedRatioInterval(m.ref, m.samples, opt.confidence);
    }
    if (m.has_ref) {
      m.verdict = Classify(m.ratio, opt.threshold, opt.resolution);
      m.regression = IsRegression(m.ratio, opt.threshold, opt.resolution);
      if (!paired && load_mismatch &&
          (m.verdict == Verdict::kSlower || m.verdict == Verdict::kFaster)) {
        m.verdict = Verdict::kTooNoisy;  // The load, not the code, may have moved it.
        m.regression = false;
      }
    }
    results.push_back(std::move(m));
  }
  const std::array<double, 3> load_after = LoadAverages();

  bool regressed = false;
  for (const Measured& m : results) regressed = regressed || m.regression;
  const bool against = ref != nullptr;
  if (!opt.output.empty()) {
    Json j;
    j["suite"] = kBenchSuiteVersion;
    j["safeqp_version"] = kVersion;
    j["machine"] = MachineJson(load_before, load_after);
    j["build"] = BuildJson();
    j["statistics"] = {
        {"confidence", opt.confidence},
        {"threshold", opt.threshold},
        {"resolution", opt.resolution},
        {"method", against ? "paired rounds: Hodges-Lehmann ratio, Wilcoxon signed-rank interval"
                           : "Hodges-Lehmann ratio, Mann-Whitney rank-sum interval"}};
    if (against) j["against"] = {{"binary", opt.against}, {"build", ref_info.build}};
    if (!opt.compare.empty()) {
      j["compare"] = {{"baseline", opt.compare}, {"notes", baseline.notes}};
    }
    j["regression"] = regressed;
    Json& benchmarks = j["benchmarks"] = Json::array();
    for (const Measured& m : results) benchmarks.push_back(MeasuredJson(m, against));
    std::ofstream f(opt.output);
    f << DumpJson(j, JsonLayout::kLines) << "\n";
    if (!f) {
      std::cerr << opt.output << ": cannot write\n";
      return kExitRunFailed;
    }
  }

  if (against) {
    std::printf("reference: %s (commit %s, flags %s)\nthis:      %s (commit %s, flags %s)\n",
                opt.against.c_str(), ref_info.commit.c_str(), ref_info.flags.c_str(),
                SelfExe().c_str(), kBuildCommit, SAFEQP_BUILD_FLAGS);
  }
  for (const std::string& n : baseline.notes) std::printf("note: %s\n", n.c_str());
  PrintTable(results, opt, against ? "reference" : (opt.compare.empty() ? nullptr : "baseline"));
  std::printf("load average (1, 5, 15 min): %s at start, %s at end; %u cores\n",
              LoadText(load_before).c_str(), LoadText(load_after).c_str(),
              std::thread::hardware_concurrency());
  for (const std::string& n : Notes(results)) std::printf("%s\n", n.c_str());
  if (against || !opt.compare.empty()) {
    std::printf(
        "ratio = this / reference (> 1: this is slower), %g %% interval; regression = "
        "slower with the whole interval above 1 + %g\n",
        100 * opt.confidence, opt.threshold);
  }
  return regressed ? kExitRunFailed : kExitOk;
}

}  // namespace

void AddBenchCommand(CLI::App& app, int* exit_code) {
  auto opt = std::make_shared<BenchOptions>();
  CLI::App* cmd = app.add_subcommand("bench", "Run the regression benchmark suite");
  cmd->add_option("-o,--output", opt->output, "Write the results (every round) as JSON");
  cmd->add_option("--compare", opt->compare,
                  "Compare with a result of bench -o (e.g. bench/baseline.json)");
  cmd->add_option("--against", opt->against,
                  "Compare with another safeqp binary, rounds interleaved on the same inputs");
  cmd->add_option(
      "--threshold", opt->threshold,
      "Slowdown that fails (exit 1) when the whole interval is beyond it (default 0.10)");
  cmd->add_option("--resolution", opt->resolution,
                  "Smallest difference called faster/slower (default 0.03)");
  cmd->add_option("--confidence", opt->confidence, "Level of the ratio intervals (default 0.95)");
  cmd->add_option("--rounds,--repetitions", opt->rounds,
                  "Timed rounds per benchmark (default: each benchmark's own, 6-20)");
  cmd->add_option("--scenarios", opt->scenarios, "Scenario folder")->capture_default_str();
  cmd->add_option("--only", opt->only, "Run only these benchmarks (repeatable)");
  cmd->add_flag("--worker", opt->worker, "Serve rounds on stdin/stdout (for --against)")->group("");
  cmd->callback([opt, exit_code]() { *exit_code = RunBench(*opt); });
}

}  // namespace safeqp::app
