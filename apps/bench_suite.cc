// The cases of `safeqp bench`, suite version 2 (kBenchSuiteVersion). Work
// per round is fixed (never sized from a timing), so every build does the
// same; units are per operation.
//
//   scale_crossing10000  scenarios/more/crossing10000.yaml (10^4 agents, first-order
//                      actuation), RPRF, 5 steps per round; runs first so that the
//                      process's peak resident memory (getrusage ru_maxrss, MiB) after
//                      its set-up and first round is its own; set-up figures: load time
//                      (LoadScenarioFile + BuildWorld), CPU and wall      CPU ns/agent-step
//   qp_rprf_shape      one SolveQp of the RPRF shape (3 vars, 13 rows), warm-started
//                      along a Sec. VI-B path; 100,000 per round         CPU ns/solve
//   filter_rprf        one RPRF evaluation (2 obstacles, n_p = 11) along that path;
//                      50,000 per round                                  CPU ns/eval
//   filter_rp20        one RP evaluation with 20 obstacles along that path;
//                      40,000 per round                                  CPU ns/eval
//   sim_sec6b          Sec. VI-B (8-state model, RPRF, 12 s at 1 ms), trace recorded
//                      to an HDF5 file; one run per round                CPU ns/agent-step
//   sim_circle32       32 quadrotors on a circle (RPRF, 1 s at 1 ms), no trace;
//                      one run per round                                 CPU ns/agent-step
//   sweep_sec6b_j1/_j2 the 5 x 5 Sec. VI-B start-position sweep (RP + RPRF, no traces)
//                      with 1 and 2 jobs; one sweep per round; on the process clock
//                      (the sweep runs on its own worker threads)   process CPU ms/run
//
// Scale cases (issue 9). The circle swap of tools/make_circle_scenario.py N
// --spacing 1 --obstacles 0 --flow (N quadrotors, the 8-state Crazyflie model,
// neighbours 1 m apart, D = 0.2, D_s = 0.4; N = 1000 is scenarios/more/circle1000.yaml)
// is generated in memory; its RPRF filter runs the first 10 steps from rest
// (10 ms, dt = dt_control = 1 ms), no trace, exact culling unless said. One
// round is max(1, 4096 / N) such runs (40,000-80,000 agent-steps).
//   scale_circle128/1000/8192  one thread, N = 128, 1000, 8192    CPU ns/agent-step
//   scale_circle1000_t2  N = 1000 on two threads; each round first times the same runs
//                      on one thread, so both halves see the same load. Per round:
//                      CPU-normalised speed-up = one-thread CPU time / the CPU time of
//                      the busier thread of the two-thread run (the calling thread's, or
//                      the rest of the process's): the speed-up on two free cores, which
//                      load does not change; beside it the speed-up at this load =
//                      one-thread CPU / two-thread wall time (what the second core bought
//                      now), wall speed-up = the ratio of wall times, and two-thread
//                      process CPU / one-thread CPU (overhead) process CPU ns/agent-step
//   scale_circle1000_moving  N = 1000, one thread, every agent starting at full speed
//                      (initial_velocity: 1 m/s toward its goal, the actuation at its
//                      steady state): the 10 steps are then the swap in flight, where
//                      agents move 1 mm per step and culling certificates expire as
//                      they do mid-run (from rest they hardly age)  CPU ns/agent-step
//   scale_circle1000_none  N = 1000 with simulation.culling: none (every neighbour);
//                      each round also times exact culling: the ratio of their CPU
//                      times is the same-round baseline          CPU ns/agent-step
#include "bench_suite.h"

#include <sys/resource.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <memory>
#include <sstream>

#include "common.h"
#include "safeqp/core/qp_solver.h"
#include "safeqp/core/safety_filter.h"
#include "safeqp/core/simulator.h"
#include "safeqp/io/h5_writer.h"
#include "safeqp/io/scenario_loader.h"
#include "safeqp/io/trace_writer.h"
#include "sweep_command.h"

namespace safeqp::app {

double ClockSeconds(clockid_t clock) {
  timespec ts{};
  clock_gettime(clock, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

std::array<double, 3> LoadAverages() {
  std::ifstream f("/proc/loadavg");
  std::array<double, 3> a;
  if (!(f >> a[0] >> a[1] >> a[2])) a.fill(std::numeric_limits<double>::quiet_NaN());
  return a;
}

double PeakRssMiB() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return static_cast<double>(ru.ru_maxrss) / 1024.0;  // KiB on Linux
}

std::string CpuModel() {
  std::ifstream f("/proc/cpuinfo");
  std::string line;
  while (std::getline(f, line)) {
    if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
  }
  return "unknown";
}

namespace {

using Clock = std::chrono::steady_clock;

/// Times one call of `fn`: the calling thread's and the process's CPU time
/// and the wall time, s.
struct Times {
  double thread = 0, process = 0, wall = 0;
};
Times TimeCall(const std::function<void()>& fn) {
  const double th0 = ClockSeconds(CLOCK_THREAD_CPUTIME_ID);
  const double pr0 = ClockSeconds(CLOCK_PROCESS_CPUTIME_ID);
  const auto t0 = Clock::now();
  fn();
  Times t;
  t.wall = std::chrono::duration<double>(Clock::now() - t0).count();
  t.thread = ClockSeconds(CLOCK_THREAD_CPUTIME_ID) - th0;
  t.process = ClockSeconds(CLOCK_PROCESS_CPUTIME_ID) - pr0;
  return t;
}

/// A round of `ops` operations done by `fn`, on the thread or process clock.
BenchRound Round(bool process_clock, long ops, const std::function<void()>& fn) {
  const Times t = TimeCall(fn);
  BenchRound r;
  r.cpu = process_clock ? t.process : t.thread;
  r.wall = t.wall;
  r.ops = ops;
  return r;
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

/// The scenario of tools/make_circle_scenario.py N --spacing 1 --obstacles 0
/// --flow (same numbers, same rounding), with the Crazyflie model file `model`.
std::string CircleScene(int n, const std::string& model, bool moving = false) {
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
    os << buf << DumpJson(Json(model)) << "}";  // A JSON string: a double-quoted YAML scalar.
    if (moving) {                               // 1 m/s (vmax) toward the goal
      std::snprintf(buf, sizeof buf, ", initial_velocity: [%.6f, %.6f]", -std::cos(t),
                    -std::sin(t));
      os << buf;
    }
    os << "}\n";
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

std::string Errors(const LoadResult& r) {
  std::string s;
  for (const LoadMessage& e : r.errors) s += (s.empty() ? "" : "\n") + e.ToString();
  return s;
}

std::shared_ptr<ScaleScene> MakeScaleScene(LoadResult r, std::string* error) {
  if (!r.ok()) {
    *error = Errors(r);
    return nullptr;
  }
  auto s = std::make_shared<ScaleScene>();
  s->scenario = std::move(r.scenario);
  s->world = s->scenario.BuildWorld();
  s->filter = SafetyFilter::Create(s->scenario.filters.back(), s->scenario.dimension);
  s->steps = s->scenario.simulation.Steps();
  s->agents = static_cast<int>(s->world.agents.size());
  return s;
}

std::shared_ptr<Scenario> LoadFile(const std::string& path, const std::vector<std::string>& sets,
                                   std::string* error) {
  LoadResult r = LoadScenarioFile(path, sets);
  if (!r.ok()) {
    *error = Errors(r);
    return nullptr;
  }
  return std::make_shared<Scenario>(std::move(r.scenario));
}

int RunsFor(int n) { return std::max(1, 4096 / n); }

/// A scale case on one thread: a round is RunsFor(N) runs of the scene.
PreparedCase OneThreadScaleCase(std::shared_ptr<ScaleScene> sc) {
  PreparedCase p;
  p.extra = {{"agents", sc->agents}};
  p.round = [sc] {
    const int runs = RunsFor(sc->agents);
    RunSummary summary;
    BenchRound r = Round(false, runs * sc->steps * sc->agents, [&] {
      for (int k = 0; k < runs; ++k) summary = sc->Run(1);
    });
    const double fallbacks = static_cast<double>(summary.culling_fallbacks) /
                             static_cast<double>(std::max(summary.qp_evaluations, 1L));
    r.extra = {{"culling_mean_rows", summary.culling_mean_rows},
               {"culling_fallbacks_per_evaluation", fallbacks}};
    return r;
  };
  return p;
}

}  // namespace

std::vector<BenchCase> BenchSuite(const std::string& scenarios) {
  std::vector<BenchCase> suite;
  const std::string model = scenarios + "/models/crazyflie.yaml";
  auto circle = [model](int n, const char* culling, std::string* error, bool moving = false) {
    std::vector<std::string> sets = {"simulation.duration=0.01"};
    if (culling != nullptr) sets.push_back(std::string("simulation.culling=") + culling);
    return MakeScaleScene(LoadScenarioString(CircleScene(n, model, moving),
                                             "circle" + std::to_string(n) + " (generated)", sets),
                          error);
  };

  // First, so that the peak resident memory is this case's own.
  suite.push_back({"scale_crossing10000", "CPU ns/agent-step", 1e9, false, 1, 6,
                   [scenarios](std::string* error) -> std::optional<PreparedCase> {
                     const double rss_before = PeakRssMiB();
                     std::shared_ptr<ScaleScene> sc;
                     const Times load = TimeCall([&] {
                       sc = MakeScaleScene(LoadScenarioFile(scenarios + "/more/crossing10000.yaml",
                                                            {"simulation.duration=0.005"}),
                                           error);
                     });
                     if (!sc) return std::nullopt;
                     const long agent_steps = sc->steps * sc->agents;
                     sc->Run(1);  // So that the peak memory includes a run.
                     PreparedCase p;
                     p.extra = {{"agents", sc->agents},
                                {"load_cpu_s", load.thread},
                                {"load_wall_s", load.wall},
                                {"peak_rss_mib", PeakRssMiB()},
                                {"peak_rss_before_mib", rss_before}};
                     p.round = [sc, agent_steps] {
                       RunSummary summary;
                       BenchRound r = Round(false, agent_steps, [&] { summary = sc->Run(1); });
                       r.extra = {{"culling_mean_rows", summary.culling_mean_rows}};
                       return r;
                     };
                     return p;
                   }});

  suite.push_back({"qp_rprf_shape", "CPU ns/solve", 1e9, false, 1, 20,
                   [](std::string*) -> std::optional<PreparedCase> {
                     auto rprf = SafetyFilter::Create(Sec6bParams(FilterType::kRprf), 2);
                     const std::vector<double> obstacles = {0.5, 0.5, -0.5, -0.5};
                     const double vc[2] = {2.0, -2.0};
                     // The QP rows the filter builds at each path point.
                     auto G = std::make_shared<std::vector<std::vector<double>>>();
                     auto h = std::make_shared<std::vector<std::vector<double>>>();
                     FilterWorkspace ws(2, 11);
                     FilterState st;
                     FilterResult res;
                     for (const auto& p : Path(1000)) {
                       st.braked = false;
                       rprf->Evaluate(p.data(), obstacles.data(), 2, vc, &st, &ws, &res);
                       G->emplace_back(ws.G.begin(), ws.G.begin() + ws.rows * 3);
                       h->emplace_back(ws.h.begin(), ws.h.begin() + ws.rows);
                     }
                     PreparedCase p;
                     p.round = [G, h] {
                       const long n = 100000;
                       return Round(false, n, [&] {
                         const double q[3] = {2.0, -2.0, 100.0};
                         QpResult r;
                         ActiveSet warm;
                         for (long k = 0; k < n; ++k) {
                           const std::size_t i = static_cast<std::size_t>(k) % G->size();
                           SolveQp(3, static_cast<int>((*h)[i].size()), (*G)[i].data(),
                                   (*h)[i].data(), q, &warm, &r);
                           warm = r.active;
                         }
                       });
                     };
                     return p;
                   }});

  suite.push_back({"filter_rprf", "CPU ns/eval", 1e9, false, 1, 20,
                   [](std::string*) -> std::optional<PreparedCase> {
                     std::shared_ptr<SafetyFilter> rprf =
                         SafetyFilter::Create(Sec6bParams(FilterType::kRprf), 2);
                     auto path = std::make_shared<std::vector<std::array<double, 2>>>(Path(1000));
                     PreparedCase p;
                     p.round = [rprf, path] {
                       const long n = 50000;
                       return Round(false, n, [&] {
                         const double obstacles[4] = {0.5, 0.5, -0.5, -0.5};
                         const double vc[2] = {2.0, -2.0};
                         FilterWorkspace ws(2, 11);
                         FilterResult res;
                         FilterState s;
                         for (long k = 0; k < n; ++k) {
                           s.braked = false;
                           rprf->Evaluate((*path)[k % path->size()].data(), obstacles, 2, vc, &s,
                                          &ws, &res);
                         }
                       });
                     };
                     return p;
                   }});

  suite.push_back(
      {"filter_rp20", "CPU ns/eval", 1e9, false, 1, 20,
       [](std::string*) -> std::optional<PreparedCase> {
         std::shared_ptr<SafetyFilter> rp = SafetyFilter::Create(Sec6bParams(FilterType::kRp), 2);
         auto obs = std::make_shared<std::vector<double>>();
         for (int k = 0; k < 10; ++k) {
           const double s = -1.8 + 0.4 * k;
           obs->insert(obs->end(), {s + 0.9, -s + 0.9, s - 0.9, -s - 0.9});
         }
         auto path = std::make_shared<std::vector<std::array<double, 2>>>(Path(1000));
         PreparedCase p;
         p.round = [rp, obs, path] {
           const long n = 40000;
           return Round(false, n, [&] {
             const double vc[2] = {2.0, -2.0};
             FilterWorkspace ws(20, 0);
             FilterResult res;
             FilterState s;
             for (long k = 0; k < n; ++k) {
               rp->Evaluate((*path)[k % path->size()].data(), obs->data(), 20, vc, &s, &ws, &res);
             }
           });
         };
         return p;
       }});

  suite.push_back({"sim_sec6b", "CPU ns/agent-step", 1e9, false, 1, 15,
                   [scenarios](std::string* error) -> std::optional<PreparedCase> {
                     std::shared_ptr<Scenario> s =
                         LoadFile(scenarios + "/paper/sec6b.yaml", {}, error);
                     if (!s) return std::nullopt;
                     auto world = std::make_shared<SimWorld>(s->BuildWorld());
                     std::shared_ptr<SafetyFilter> filter = SafetyFilter::Create(s->filters[1], 2);
                     PreparedCase p;
                     p.round = [s, world, filter] {
                       const std::string tmp =
                           "/tmp/safeqp_bench_" + std::to_string(::getpid()) + ".h5";
                       return Round(false, s->simulation.Steps(), [&] {
                         H5Writer out(tmp);  // Never committed: the temporary file is removed.
                         H5TraceSink sink(&out, s->filters[1]);
                         Simulate(*world, *filter, s->simulation, &sink);
                       });
                     };
                     return p;
                   }});

  suite.push_back(
      {"sim_circle32", "CPU ns/agent-step", 1e9, false, 1, 15,
       [scenarios](std::string* error) -> std::optional<PreparedCase> {
         std::shared_ptr<Scenario> s =
             LoadFile(scenarios + "/more/circle32.yaml", {"simulation.duration=1"}, error);
         if (!s) return std::nullopt;
         auto world = std::make_shared<SimWorld>(s->BuildWorld());
         std::shared_ptr<SafetyFilter> filter = SafetyFilter::Create(s->filters.back(), 2);
         const long agent_steps = s->simulation.Steps() * static_cast<long>(world->agents.size());
         PreparedCase p;
         p.round = [s, world, filter, agent_steps] {
           return Round(false, agent_steps,
                        [&] { Simulate(*world, *filter, s->simulation, nullptr); });
         };
         return p;
       }});

  for (const int j : {1, 2}) {
    suite.push_back({"sweep_sec6b_j" + std::to_string(j), "proc CPU ms/run", 1e3, true, j, 8,
                     [scenarios, j](std::string* error) -> std::optional<PreparedCase> {
                       const std::string sweep = scenarios + "/sweeps/sec6b_start_small.yaml";
                       if (!std::ifstream(sweep)) {
                         *error = sweep + ": cannot read";
                         return std::nullopt;
                       }
                       PreparedCase p;
                       p.round = [sweep, j] {
                         const std::string out =
                             "/tmp/safeqp_bench_sweep_" + std::to_string(::getpid()) + ".h5";
                         BenchRound r = Round(true, 50, [&] {  // 25 points x 2 filters
                           std::remove(out.c_str());
                           SweepOptions so;
                           so.sweep = sweep;
                           so.output = out;
                           so.jobs = j;
                           so.quiet = true;
                           RunSweep(so);
                         });
                         std::remove(out.c_str());
                         return r;
                       };
                       return p;
                     }});
  }

  for (const int n : {128, 1000, 8192}) {
    suite.push_back({"scale_circle" + std::to_string(n), "CPU ns/agent-step", 1e9, false, 1, 6,
                     [circle, n](std::string* error) -> std::optional<PreparedCase> {
                       std::shared_ptr<ScaleScene> sc = circle(n, nullptr, error);
                       if (!sc) return std::nullopt;
                       return OneThreadScaleCase(sc);
                     }});
  }

  suite.push_back({"scale_circle1000_moving", "CPU ns/agent-step", 1e9, false, 1, 6,
                   [circle](std::string* error) -> std::optional<PreparedCase> {
                     std::shared_ptr<ScaleScene> sc = circle(1000, nullptr, error, true);
                     if (!sc) return std::nullopt;
                     return OneThreadScaleCase(sc);
                   }});

  suite.push_back({"scale_circle1000_t2", "proc CPU ns/agent-step", 1e9, true, 2, 6,
                   [circle](std::string* error) -> std::optional<PreparedCase> {
                     std::shared_ptr<ScaleScene> sc = circle(1000, nullptr, error);
                     if (!sc) return std::nullopt;
                     PreparedCase p;
                     p.extra = {{"agents", 1000}, {"threads", 2}};
                     p.round = [sc] {
                       const int runs = RunsFor(1000);
                       auto runs_on = [&](int threads) {
                         for (int k = 0; k < runs; ++k) sc->Run(threads);
                       };
                       const Times one = TimeCall([&] { runs_on(1); });
                       const Times two = TimeCall([&] { runs_on(2); });
                       BenchRound r;
                       r.cpu = two.process;
                       r.wall = two.wall;
                       r.ops = runs * sc->steps * 1000;
                       // The busier of the two threads bounds the wall time on two free cores.
                       r.extra = {{"cpu_normalised_speedup",
                                   one.thread / std::max(two.thread, two.process - two.thread)},
                                  {"speedup_at_this_load", one.thread / two.wall},
                                  {"wall_speedup", one.wall / two.wall},
                                  {"cpu_overhead", two.process / one.thread}};
                       return r;
                     };
                     return p;
                   }});

  suite.push_back({"scale_circle1000_none", "CPU ns/agent-step", 1e9, false, 1, 6,
                   [circle](std::string* error) -> std::optional<PreparedCase> {
                     std::shared_ptr<ScaleScene> exact = circle(1000, nullptr, error);
                     std::shared_ptr<ScaleScene> none = circle(1000, "none", error);
                     if (!exact || !none) return std::nullopt;
                     PreparedCase p;
                     p.extra = {{"agents", 1000}};
                     p.round = [exact, none] {
                       const Times e = TimeCall([&] { exact->Run(1); });
                       const Times u = TimeCall([&] { none->Run(1); });
                       BenchRound r;
                       r.cpu = u.thread;
                       r.wall = u.wall;
                       r.ops = none->steps * 1000;
                       r.extra = {{"ratio_to_exact_culling", u.thread / e.thread}};
                       return r;
                     };
                     return p;
                   }});
  return suite;
}

}  // namespace safeqp::app
