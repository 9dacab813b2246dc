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
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <memory>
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
       << ", \"ops_per_repetition\": " << r.ops << "}" << (i + 1 < results.size() ? "," : "")
       << "\n";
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
  std::printf("%-18s %14s %12s %12s %12s", "benchmark", "unit", "median", "min", "max");
  if (!baseline.empty()) std::printf(" %10s", "vs base");
  std::printf("\n");
  for (const Result& r : results) {
    std::printf("%-18s %14s %12.4g %12.4g %12.4g", r.name.c_str(), r.unit.c_str(), r.median, r.min,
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
