// safeqp bench [-o RESULT.json] [--compare BASELINE.json] [--threshold 0.10]
//              [--repetitions 7] [--scenarios DIR] [--only NAME]...
//
// The regression benchmark suite. Each benchmark runs one warm-up, then
// `repetitions` timed repetitions of a fixed amount of work (sized during the
// warm-up to take about 0.2 s); it reports the median, min and max time per
// operation. With --compare, each benchmark's median is divided by the
// baseline's and the command exits 1 when one regressed: its median is more
// than `threshold` above the baseline median AND even its fastest repetition
// is slower than the baseline median (so one noisy repetition cannot fail it).
//
//   qp_rprf_shape      one SolveQp of the RPRF shape (3 vars, 13 rows), warm-started
//                      along a Sec. VI-B path                               ns/solve
//   filter_rprf        one RPRF evaluation (2 obstacles, n_p = 11) along that path  ns/eval
//   filter_rp20        one RP evaluation with 20 obstacles along that path          ns/eval
//   sim_sec6b          Sec. VI-B (8-state model, RPRF, 12 s at 1 ms), trace recorded
//                      to an HDF5 file                                  ns/agent-step
//   sim_circle32       32 quadrotors on a circle (RPRF, 2 s at 1 ms), no trace   ns/agent-step
//   sweep_sec6b_j1/_j2 the 5 x 5 Sec. VI-B start-position sweep (RP + RPRF, no traces)
//                      on 1 and on 2 threads                                    ms/run
//
// Scale cases (issue 9). The circle swap of tools/make_circle_scenario.py N
// --spacing 1 --obstacles 0 --flow (N quadrotors, the 8-state Crazyflie model,
// neighbours 1 m apart, D = 0.2, D_s = 0.4; N = 1000 is scenarios/more/circle1000.yaml)
// is generated in memory; its RPRF filter runs the first 10 steps from rest
// (10 ms, dt = dt_control = 1 ms), no trace, exact culling unless said. One
// round is max(1, 4096 / N) such runs, so every round is 40,000-80,000
// agent-steps; one untimed round, then max(1, repetitions / 2) timed rounds
// (3 by default); each figure is the median over rounds. CPU time is the calling thread's
// (CLOCK_THREAD_CPUTIME_ID) for one thread, the process's
// (CLOCK_PROCESS_CPUTIME_ID) for two; wall time (steady clock) beside it.
// The median is reported as CPU ns per agent-step (for --compare); the
// summary prints agent-steps per CPU-second and the load average.
//   scale_circle128/1000/8192  one thread, N = 128, 1000, 8192    CPU ns/agent-step
//                      with two or more of them: the growth exponent, the least-squares
//                      slope of log(CPU time per step) over log N
//   scale_circle1000_t2  N = 1000 on two threads, rounds alternating with
//                      one-thread rounds; CPU-normalised speed-up = one-thread
//                      CPU time / two-thread wall time (a loaded machine can
//                      only lower it), critical-path speed-up = one-thread CPU /
//                      the CPU time of the busier thread of the two-thread run
//                      (the calling thread's, or the rest of the process's: an
//                      estimate for two free cores), wall speed-up = the ratio
//                      of wall times, and two-thread process CPU / one-thread
//                      CPU (overhead)
//                                                        process CPU ns/agent-step
//   scale_circle1000_none  N = 1000 with simulation.culling: none (every neighbour),
//                      rounds alternating with exact culling: the ratio of their
//                      CPU times is the same-run baseline                CPU ns/agent-step
//   scale_crossing10000  scenarios/more/crossing10000.yaml (10^4 agents, first-order
//                      actuation), RPRF, 5 steps, no untimed round; also
//                      its load time (LoadScenarioFile + BuildWorld) and the
//                      process's peak resident memory (getrusage ru_maxrss, MiB),
//                      runs first so the peak is its own      CPU ns/agent-step
#include <sys/resource.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <thread>

#include <yaml-cpp/yaml.h>

#include "actions.h"
#include "commands.h"
#include "common.h"
#include "safeqp/core/version.h"
#include "safeqp/io/h5_writer.h"
#include "safeqp/io/scenario_loader.h"
#include "safeqp/io/trace_writer.h"
#include "sweep_command.h"

#ifndef SAFEQP_DEFAULT_SOURCE_DIR
#define SAFEQP_DEFAULT_SOURCE_DIR "."
#endif

namespace safeqp::app {

namespace {

struct BenchOptions {
  std::string output;
  std::string compare;
  double threshold = 0.10;
  int repetitions = 7;
  std::string scenarios = std::string(SAFEQP_DEFAULT_SOURCE_DIR) + "/scenarios";
  std::vector<std::string> only;
};

struct Result {
  std::string name, unit;
  double median = 0, min = 0, max = 0;
  long ops = 0;
  int reps = 0;
  /// Further figures of a scale case, written to the JSON beside the median.
  std::vector<std::pair<std::string, double>> extra;
};

using Clock = std::chrono::steady_clock;

/// `work(n)` performs n operations and returns how many it did.
Result Measure(const std::string& name, const std::string& unit, double scale, int reps,
               const std::function<long(long)>& work, long min_ops = 1) {
  // Warm-up sizes the work to about 0.2 s per repetition.
  long n = min_ops;
  for (;;) {
    const auto t0 = Clock::now();
    work(n);
    const double s = std::chrono::duration<double>(Clock::now() - t0).count();
    if (s > 0.05 || n > (1L << 40)) {
      n = std::max(min_ops, static_cast<long>(n * 0.2 / std::max(s, 1e-9)));
      break;
    }
    n *= 4;
  }
  std::vector<double> per_op;
  long ops = 0;
  for (int r = 0; r < reps; ++r) {
    const auto t0 = Clock::now();
    const long done = work(n);
    const double s = std::chrono::duration<double>(Clock::now() - t0).count();
    per_op.push_back(s / static_cast<double>(std::max(done, 1L)) * scale);
    ops = done;
  }
  std::sort(per_op.begin(), per_op.end());
  Result res;
  res.name = name;
  res.unit = unit;
  res.median = per_op[per_op.size() / 2];
  res.min = per_op.front();
  res.max = per_op.back();
  res.ops = ops;
  res.reps = reps;
  return res;
}

// Positions along the Sec. VI-B path from [-2, 2] to [2, -2].
std::vector<std::array<double, 2>> Path(int n) {
  std::vector<std::array<double, 2>> p(n);
  for (int k = 0; k < n; ++k) {
    const double s = static_cast<double>(k) / (n - 1);
    p[k] = {-2.0 + 4.0 * s, 2.0 - 4.0 * s};
  }
  return p;
}

FilterParams Sec6bParams(FilterType type) {
  FilterParams fp;
  fp.type = type;
  fp.barrier.D = 0.6;
  fp.barrier.D_s = 0.65;
  fp.barrier.alpha_c = 0.75;
  return fp;
}

std::string CpuModel() {
  std::ifstream f("/proc/cpuinfo");
  std::string line;
  while (std::getline(f, line)) {
    if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
  }
  return "unknown";
}

double ClockSeconds(clockid_t clock) {
  timespec ts{};
  clock_gettime(clock, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

/// The 1, 5 and 15 minute load averages (/proc/loadavg); NaN when unreadable.
std::array<double, 3> LoadAverages() {
  std::ifstream f("/proc/loadavg");
  std::array<double, 3> a;
  if (!(f >> a[0] >> a[1] >> a[2])) a.fill(std::numeric_limits<double>::quiet_NaN());
  return a;
}

std::string LoadAverageText() {
  const std::array<double, 3> a = LoadAverages();
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.2f %.2f %.2f", a[0], a[1], a[2]);
  return buf;
}

/// Peak resident set size of this process so far, MiB (ru_maxrss is in KiB on Linux).
double PeakRssMiB() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return static_cast<double>(ru.ru_maxrss) / 1024.0;
}

/// CPU time on `clock`, the calling thread's and the process's CPU time, and
/// the wall time of one call of `fn`, s.
struct RoundTimes {
  double cpu = 0, thread = 0, process = 0, wall = 0;
};
RoundTimes TimeRound(clockid_t clock, const std::function<void()>& fn) {
  const double th0 = ClockSeconds(CLOCK_THREAD_CPUTIME_ID);
  const double pr0 = ClockSeconds(CLOCK_PROCESS_CPUTIME_ID);
  const auto t0 = Clock::now();
  fn();
  RoundTimes r;
  r.wall = std::chrono::duration<double>(Clock::now() - t0).count();
  r.thread = ClockSeconds(CLOCK_THREAD_CPUTIME_ID) - th0;
  r.process = ClockSeconds(CLOCK_PROCESS_CPUTIME_ID) - pr0;
  r.cpu = clock == CLOCK_THREAD_CPUTIME_ID ? r.thread : r.process;
  return r;
}

/// The median (the upper one for an even count, as Measure reports).
double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

/// A Result in ns per agent-step from per-round seconds.
Result PerAgentStep(const std::string& name, const std::string& unit,
                    const std::vector<double>& seconds, long agent_steps) {
  std::vector<double> ns;
  for (double x : seconds) ns.push_back(x / static_cast<double>(agent_steps) * 1e9);
  std::sort(ns.begin(), ns.end());
  Result r;
  r.name = name;
  r.unit = unit;
  r.median = ns[ns.size() / 2];
  r.min = ns.front();
  r.max = ns.back();
  r.ops = agent_steps;
  r.reps = static_cast<int>(ns.size());
  return r;
}

/// The scenario of tools/make_circle_scenario.py N --spacing 1 --obstacles 0
/// --flow (same numbers, same rounding), with the Crazyflie model file `model`.
std::string CircleScene(int n, const std::string& model) {
  const double kPi = 3.14159265358979323846;
  const double radius = 1.0 / (2 * std::sin(kPi / n));
  std::ostringstream os;
  os << "name: circle" << n << "\nsafety: {D: 0.2, D_s: 0.4, alpha_V: {family: linear, c: 0.3}}\n"
     << "agents:\n";
  char buf[512];
  for (int k = 0; k < n; ++k) {
    const double t = 2 * kPi * k / n;
    const double x = radius * std::cos(t), y = radius * std::sin(t);
    std::snprintf(buf, sizeof buf,
                  "  - {name: a%d, position: [%.6f, %.6f], command: {type: goto_goal, goal: "
                  "[%.6f, %.6f], gain: 1.0, vmax: 1.0, tolerance: 0.05}, actuation: {type: "
                  "linear, model: ",
                  k + 1, x, y, -x, -y);
    os << buf << JsonString(model) << "}}\n";
  }
  os << "filters:\n  - {name: rp, type: rp, delta: 100}\n"
     << "  - {name: rprf, type: rprf, delta: 100, basis: {type: polygon, n_p: 11},"
     << " c_K: 1, c_P: 1}\n"
     << "simulation: {dt: 0.001, dt_control: 0.001, duration: 20}\n";
  return os.str();
}

/// A loaded world with its RPRF filter (the scenario's last filter).
struct ScaleScene {
  Scenario scenario;
  SimWorld world;
  std::unique_ptr<SafetyFilter> filter;
  long steps = 0;
  int agents = 0;
  /// One Simulate without a trace on `threads` threads.
  RunSummary Run(int threads) const {
    ExecutionOptions exec;
    exec.threads = threads;
    return Simulate(world, *filter, scenario.simulation, nullptr, nullptr, exec);
  }
};

std::optional<ScaleScene> MakeScaleScene(LoadResult r) {
  for (const LoadMessage& e : r.errors) std::cerr << e.ToString() << "\n";
  if (!r.ok()) return std::nullopt;
  ScaleScene s;
  s.scenario = std::move(r.scenario);
  s.world = s.scenario.BuildWorld();
  s.filter = SafetyFilter::Create(s.scenario.filters.back(), s.scenario.dimension);
  s.steps = s.scenario.simulation.Steps();
  s.agents = static_cast<int>(s.world.agents.size());
  return s;
}

std::string ResultsJson(const std::vector<Result>& results) {
  std::ostringstream os;
  os << "{\n  \"safeqp_version\": " << JsonString(kVersion) << ",\n  \"machine\": {\"cores\": "
     << std::thread::hardware_concurrency() << ", \"cpu\": " << JsonString(CpuModel())
     << "},\n  \"build\": {\"compiler\": " << JsonString(__VERSION__)
#ifdef NDEBUG
     << ", \"assertions\": false"
#else
     << ", \"assertions\": true"
#endif
     << "},\n  \"benchmarks\": [\n";
  for (std::size_t i = 0; i < results.size(); ++i) {
    const Result& r = results[i];
    os << "    {\"name\": " << JsonString(r.name) << ", \"unit\": " << JsonString(r.unit)
       << ", \"median\": " << JsonNumber(r.median) << ", \"min\": " << JsonNumber(r.min)
       << ", \"max\": " << JsonNumber(r.max) << ", \"repetitions\": " << r.reps
       << ", \"ops_per_repetition\": " << r.ops;
    for (const auto& [key, value] : r.extra)
      os << ", " << JsonString(key) << ": " << JsonNumber(value);
    os << "}" << (i + 1 < results.size() ? "," : "") << "\n";
  }
  os << "  ]\n}\n";
  return os.str();
}

int RunBench(const BenchOptions& opt) {
  if (opt.repetitions < 1 || !(opt.threshold >= 0)) {
    std::cerr << "--repetitions must be >= 1 and --threshold >= 0\n";
    return kExitBadInput;
  }
  std::map<std::string, Result> baseline;
  if (!opt.compare.empty()) {
    try {
      const YAML::Node b = YAML::LoadFile(opt.compare);
      for (const YAML::Node& x : b["benchmarks"]) {
        Result r;
        r.name = x["name"].as<std::string>();
        r.median = x["median"].as<double>();
        r.min = x["min"].as<double>();
        baseline[r.name] = r;
      }
    } catch (const std::exception& e) {
      std::cerr << opt.compare << ": not a safeqp bench result (" << e.what() << ")\n";
      return kExitBadInput;
    }
  }
  auto wanted = [&](const std::string& n) {
    return opt.only.empty() || std::find(opt.only.begin(), opt.only.end(), n) != opt.only.end();
  };
  std::vector<Result> results;
  const int reps = opt.repetitions;
  const std::vector<double> obstacles = {0.5, 0.5, -0.5, -0.5};
  const auto path = Path(1000);
  const double vc[2] = {2.0, -2.0};

  const std::string load_at_start = LoadAverageText();
  std::vector<std::string> notes;  // Figures of the scale cases, printed after the table.
  char line[512];
  const int scale_rounds = std::max(1, reps / 2);
  // First, so that the peak resident memory is this case's own.
  if (wanted("scale_crossing10000")) {
    const double rss_before = PeakRssMiB();
    const double c0 = ClockSeconds(CLOCK_THREAD_CPUTIME_ID);
    const auto t0 = Clock::now();
    std::optional<ScaleScene> sc = MakeScaleScene(LoadScenarioFile(
        opt.scenarios + "/more/crossing10000.yaml", {"simulation.duration=0.005"}));
    if (!sc) return kExitBadInput;
    const double load_cpu = ClockSeconds(CLOCK_THREAD_CPUTIME_ID) - c0;
    const double load_wall = std::chrono::duration<double>(Clock::now() - t0).count();
    const long agent_steps = sc->steps * sc->agents;
    std::vector<double> cpu, wall;
    RunSummary summary;
    for (int r = 0; r < scale_rounds; ++r) {
      const RoundTimes t = TimeRound(CLOCK_THREAD_CPUTIME_ID, [&] { summary = sc->Run(1); });
      cpu.push_back(t.cpu);
      wall.push_back(t.wall);
    }
    Result res = PerAgentStep("scale_crossing10000", "CPU ns/agent-step", cpu, agent_steps);
    const double peak = PeakRssMiB();
    res.extra = {{"agents", sc->agents},
                 {"agent_steps_per_cpu_s", agent_steps / Median(cpu)},
                 {"wall_ns_per_agent_step", Median(wall) / agent_steps * 1e9},
                 {"load_cpu_s", load_cpu},
                 {"load_wall_s", load_wall},
                 {"peak_rss_mib", peak},
                 {"peak_rss_before_mib", rss_before},
                 {"culling_mean_rows", summary.culling_mean_rows},
                 {"load_average_1min", LoadAverages()[0]}};
    results.push_back(res);
    std::snprintf(line, sizeof line,
                  "scale_crossing10000: N = %d, %ld steps: %.3g agent-steps per CPU-second "
                  "(%.3g per wall-second); loading %.2f s CPU (%.2f s wall); peak RSS %.0f MiB "
                  "(%.0f MiB before); load average %s",
                  sc->agents, sc->steps, agent_steps / Median(cpu), agent_steps / Median(wall),
                  load_cpu, load_wall, peak, rss_before, LoadAverageText().c_str());
    notes.push_back(line);
  }
  if (wanted("qp_rprf_shape") || wanted("filter_rprf")) {
    auto rprf = SafetyFilter::Create(Sec6bParams(FilterType::kRprf), 2);
    // The QP rows the filter builds at each path point.
    std::vector<std::vector<double>> G, h;
    FilterWorkspace ws(2, 11);
    FilterState st;
    FilterResult res;
    for (const auto& p : path) {
      st.braked = false;
      rprf->Evaluate(p.data(), obstacles.data(), 2, vc, &st, &ws, &res);
      G.emplace_back(ws.G.begin(), ws.G.begin() + ws.rows * 3);
      h.emplace_back(ws.h.begin(), ws.h.begin() + ws.rows);
    }
    const double q[3] = {2.0, -2.0, 100.0};
    if (wanted("qp_rprf_shape")) {
      results.push_back(Measure("qp_rprf_shape", "ns/solve", 1e9, reps, [&](long n) {
        QpResult r;
        ActiveSet warm;
        for (long k = 0; k < n; ++k) {
          const std::size_t i = static_cast<std::size_t>(k % G.size());
          SolveQp(3, static_cast<int>(h[i].size()), G[i].data(), h[i].data(), q, &warm, &r);
          warm = r.active;
        }
        return n;
      }, 1000));
    }
    if (wanted("filter_rprf")) {
      results.push_back(Measure("filter_rprf", "ns/eval", 1e9, reps, [&](long n) {
        FilterState s;
        for (long k = 0; k < n; ++k) {
          s.braked = false;
          rprf->Evaluate(path[k % path.size()].data(), obstacles.data(), 2, vc, &s, &ws, &res);
        }
        return n;
      }, 1000));
    }
  }
  if (wanted("filter_rp20")) {
    auto rp = SafetyFilter::Create(Sec6bParams(FilterType::kRp), 2);
    std::vector<double> obs;
    for (int k = 0; k < 10; ++k) {
      const double s = -1.8 + 0.4 * k;
      obs.insert(obs.end(), {s + 0.9, -s + 0.9, s - 0.9, -s - 0.9});
    }
    FilterWorkspace ws(20, 0);
    FilterResult res;
    results.push_back(Measure("filter_rp20", "ns/eval", 1e9, reps, [&](long n) {
      FilterState s;
      for (long k = 0; k < n; ++k) {
        rp->Evaluate(path[k % path.size()].data(), obs.data(), 20, vc, &s, &ws, &res);
      }
      return n;
    }, 1000));
  }
  auto load = [&](const std::string& rel, const std::vector<std::string>& sets) -> std::optional<Scenario> {
    LoadResult r = LoadScenarioFile(opt.scenarios + "/" + rel, sets);
    for (const LoadMessage& e : r.errors) std::cerr << e.ToString() << "\n";
    if (!r.ok()) return std::nullopt;
    return r.scenario;
  };
  if (wanted("sim_sec6b")) {
    std::optional<Scenario> s = load("paper/sec6b.yaml", {});
    if (!s) return kExitBadInput;
    const SimWorld world = s->BuildWorld();
    auto filter = SafetyFilter::Create(s->filters[1], 2);
    const std::string tmp = "/tmp/safeqp_bench_" + std::to_string(::getpid()) + ".h5";
    const long steps = s->simulation.Steps();
    results.push_back(Measure("sim_sec6b", "ns/agent-step", 1e9, reps, [&](long n) {
      for (long k = 0; k < n; ++k) {
        H5Writer out(tmp);  // Never committed: the temporary file is removed.
        H5TraceSink sink(&out, s->filters[1]);
        Simulate(world, *filter, s->simulation, &sink);
      }
      return n * steps;
    }));
  }
  if (wanted("sim_circle32")) {
    std::optional<Scenario> s = load("more/circle32.yaml", {"simulation.duration=2"});
    if (!s) return kExitBadInput;
    const SimWorld world = s->BuildWorld();
    const FilterParams* fp = &s->filters.back();
    auto filter = SafetyFilter::Create(*fp, 2);
    const long agent_steps = s->simulation.Steps() * static_cast<long>(world.agents.size());
    results.push_back(Measure("sim_circle32", "ns/agent-step", 1e9, reps, [&](long n) {
      for (long k = 0; k < n; ++k) Simulate(world, *filter, s->simulation, nullptr);
      return n * agent_steps;
    }));
  }
  for (const int j : {1, 2}) {
    const std::string name = "sweep_sec6b_j" + std::to_string(j);
    if (!wanted(name)) continue;
    const std::string out = "/tmp/safeqp_bench_sweep_" + std::to_string(::getpid()) + ".h5";
    results.push_back(Measure(name, "ms/run", 1e3, std::min(reps, 3), [&](long n) {
      for (long k = 0; k < n; ++k) {
        std::remove(out.c_str());
        SweepOptions so;
        so.sweep = opt.scenarios + "/sweeps/sec6b_start_small.yaml";
        so.output = out;
        so.jobs = j;
        so.quiet = true;
        RunSweep(so);
      }
      std::remove(out.c_str());
      return n * 50;  // 25 points x 2 filters.
    }));
  }

  // The circle swap at scale (file comment).
  const std::string model = opt.scenarios + "/models/crazyflie.yaml";
  auto circle = [&](int n, const char* culling) {
    std::vector<std::string> sets = {"simulation.duration=0.01"};
    if (culling != nullptr) sets.push_back(std::string("simulation.culling=") + culling);
    return MakeScaleScene(LoadScenarioString(CircleScene(n, model),
                                             "circle" + std::to_string(n) + " (generated)", sets));
  };
  const auto runs_for = [](int n) { return std::max(1, 4096 / n); };
  std::vector<std::pair<double, double>> growth;  // (N, CPU s per step)
  for (const int n : {128, 1000, 8192}) {
    const std::string name = "scale_circle" + std::to_string(n);
    if (!wanted(name)) continue;
    std::optional<ScaleScene> sc = circle(n, nullptr);
    if (!sc) return kExitBadInput;
    const int runs = runs_for(n);
    const long steps = runs * sc->steps, agent_steps = steps * n;
    RunSummary summary;
    auto round = [&] {
      for (int k = 0; k < runs; ++k) summary = sc->Run(1);
    };
    round();  // Untimed.
    std::vector<double> cpu, wall;
    for (int r = 0; r < scale_rounds; ++r) {
      const RoundTimes t = TimeRound(CLOCK_THREAD_CPUTIME_ID, round);
      cpu.push_back(t.cpu);
      wall.push_back(t.wall);
    }
    Result res = PerAgentStep(name, "CPU ns/agent-step", cpu, agent_steps);
    const double per_step = Median(cpu) / steps;
    const double fallbacks = static_cast<double>(summary.culling_fallbacks) /
                             static_cast<double>(std::max(summary.qp_evaluations, 1L));
    growth.emplace_back(n, per_step);
    res.extra = {{"agents", n},
                 {"agent_steps_per_cpu_s", agent_steps / Median(cpu)},
                 {"agent_steps_per_wall_s", agent_steps / Median(wall)},
                 {"cpu_ms_per_step", per_step * 1e3},
                 {"culling_mean_rows", summary.culling_mean_rows},
                 {"culling_fallbacks_per_evaluation", fallbacks},
                 {"load_average_1min", LoadAverages()[0]}};
    results.push_back(res);
    std::snprintf(line, sizeof line,
                  "%s: N = %d: %.3g agent-steps per CPU-second (%.3g per wall-second), "
                  "%.3g ms CPU per step, %.1f neighbour rows per evaluation, %.2f culling "
                  "fallbacks per evaluation; load average %s",
                  name.c_str(), n, agent_steps / Median(cpu), agent_steps / Median(wall),
                  per_step * 1e3, summary.culling_mean_rows, fallbacks, LoadAverageText().c_str());
    notes.push_back(line);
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
    const double slope = sxy / sxx;
    results.back().extra.emplace_back("growth_exponent", slope);
    std::snprintf(line, sizeof line,
                  "growth exponent of CPU time per step over N = %g..%g (%zu sizes): %.3f",
                  growth.front().first, growth.back().first, growth.size(), slope);
    notes.push_back(line);
  }
  if (wanted("scale_circle1000_t2")) {
    std::optional<ScaleScene> sc = circle(1000, nullptr);
    if (!sc) return kExitBadInput;
    const int runs = runs_for(1000);
    const long agent_steps = runs * sc->steps * 1000;
    auto round = [&](int threads) {
      for (int k = 0; k < runs; ++k) sc->Run(threads);
    };
    round(1);  // Untimed.
    round(2);
    // Rounds alternate so that both see the same load; ratios are per pair.
    std::vector<double> cpu2, wall2, normalised, critical, wall_ratio, overhead;
    for (int r = 0; r < scale_rounds; ++r) {
      const RoundTimes one = TimeRound(CLOCK_THREAD_CPUTIME_ID, [&] { round(1); });
      const RoundTimes two = TimeRound(CLOCK_PROCESS_CPUTIME_ID, [&] { round(2); });
      cpu2.push_back(two.cpu);
      wall2.push_back(two.wall);
      normalised.push_back(one.cpu / two.wall);
      // The busier of the two threads bounds the wall time on two free cores.
      critical.push_back(one.cpu / std::max(two.thread, two.process - two.thread));
      wall_ratio.push_back(one.wall / two.wall);
      overhead.push_back(two.cpu / one.cpu);
    }
    Result res = PerAgentStep("scale_circle1000_t2", "proc CPU ns/agent-step", cpu2, agent_steps);
    res.extra = {{"agents", 1000},
                 {"threads", 2},
                 {"agent_steps_per_wall_s", agent_steps / Median(wall2)},
                 {"cpu_normalised_speedup", Median(normalised)},
                 {"critical_path_speedup", Median(critical)},
                 {"wall_speedup", Median(wall_ratio)},
                 {"cpu_overhead", Median(overhead)},
                 {"load_average_1min", LoadAverages()[0]}};
    results.push_back(res);
    std::snprintf(line, sizeof line,
                  "scale_circle1000_t2: two threads at N = 1000: speed-up %.2fx CPU-normalised "
                  "(one-thread CPU time / two-thread wall time), %.2fx on the critical path "
                  "(one-thread CPU / the busier thread's CPU), %.2fx wall; two-thread process "
                  "CPU / one-thread CPU %.2f; load average %s",
                  Median(normalised), Median(critical), Median(wall_ratio), Median(overhead),
                  LoadAverageText().c_str());
    notes.push_back(line);
  }
  if (wanted("scale_circle1000_none")) {
    std::optional<ScaleScene> exact = circle(1000, nullptr);
    std::optional<ScaleScene> none = circle(1000, "none");
    if (!exact || !none) return kExitBadInput;
    const long agent_steps = none->steps * 1000;
    exact->Run(1);  // Untimed.
    none->Run(1);
    std::vector<double> cpu, ratio;
    for (int r = 0; r < scale_rounds; ++r) {
      const RoundTimes e = TimeRound(CLOCK_THREAD_CPUTIME_ID, [&] { exact->Run(1); });
      const RoundTimes u = TimeRound(CLOCK_THREAD_CPUTIME_ID, [&] { none->Run(1); });
      cpu.push_back(u.cpu);
      ratio.push_back(u.cpu / e.cpu);
    }
    Result res = PerAgentStep("scale_circle1000_none", "CPU ns/agent-step", cpu, agent_steps);
    res.extra = {{"agents", 1000},
                 {"agent_steps_per_cpu_s", agent_steps / Median(cpu)},
                 {"ratio_to_exact_culling", Median(ratio)},
                 {"load_average_1min", LoadAverages()[0]}};
    results.push_back(res);
    std::snprintf(line, sizeof line,
                  "scale_circle1000_none: every neighbour (culling: none) at N = 1000: %.3g "
                  "agent-steps per CPU-second, %.2fx the CPU time of exact culling (same "
                  "steps, alternating rounds); load average %s",
                  agent_steps / Median(cpu), Median(ratio), LoadAverageText().c_str());
    notes.push_back(line);
  }

  const std::string json = ResultsJson(results);
  if (!opt.output.empty()) {
    std::ofstream f(opt.output);
    f << json;
    if (!f) {
      std::cerr << opt.output << ": cannot write\n";
      return kExitRunFailed;
    }
  }
  bool regressed = false;
  std::printf("%-22s %24s %12s %12s %12s", "benchmark", "unit", "median", "min", "max");
  if (!baseline.empty()) std::printf(" %10s", "vs base");
  std::printf("\n");
  for (const Result& r : results) {
    std::printf("%-22s %24s %12.4g %12.4g %12.4g", r.name.c_str(), r.unit.c_str(), r.median, r.min,
                r.max);
    const auto b = baseline.find(r.name);
    if (b != baseline.end()) {
      const double ratio = r.median / b->second.median;
      const bool bad = ratio > 1.0 + opt.threshold && r.min > b->second.median;
      regressed = regressed || bad;
      std::printf(" %9.3fx%s", ratio, bad ? "  REGRESSED" : "");
    }
    std::printf("\n");
  }
  const auto find = [&](const std::string& n) -> const Result* {
    for (const Result& r : results) {
      if (r.name == n) return &r;
    }
    return nullptr;
  };
  if (const Result* a = find("sweep_sec6b_j1")) {
    if (const Result* b = find("sweep_sec6b_j2")) {
      std::printf("two-thread sweep speed-up: %.2fx\n", a->median / b->median);
    }
  }
  if (!notes.empty()) {
    std::printf("load average (1, 5, 15 min): %s at start, %s at end\n", load_at_start.c_str(),
                LoadAverageText().c_str());
    for (const std::string& n : notes) std::printf("%s\n", n.c_str());
  }
  return regressed ? kExitRunFailed : kExitOk;
}

}  // namespace

void AddBenchCommand(CLI::App& app, int* exit_code) {
  auto opt = std::make_shared<BenchOptions>();
  CLI::App* cmd = app.add_subcommand("bench", "Run the regression benchmark suite");
  cmd->add_option("-o,--output", opt->output, "Write the results as JSON");
  cmd->add_option("--compare", opt->compare, "Compare with a baseline JSON (e.g. bench/baseline.json)");
  cmd->add_option("--threshold", opt->threshold, "Allowed slowdown of the median (default 0.10)");
  cmd->add_option("--repetitions", opt->repetitions, "Timed repetitions per benchmark (default 7)");
  cmd->add_option("--scenarios", opt->scenarios, "Scenario folder")->capture_default_str();
  cmd->add_option("--only", opt->only, "Run only these benchmarks (repeatable)");
  cmd->callback([opt, exit_code]() { *exit_code = RunBench(*opt); });
}

}  // namespace safeqp::app
