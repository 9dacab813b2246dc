// safeqp sweep SWEEP.yaml -o OUT.h5 [--set PATH=VALUE]... [-j N] [--shard K/N]
//              [--csv FILE] [--traces DIR] [--decimate K] [--quiet]
// safeqp merge SHARD.h5... -o OUT.h5 [--csv FILE]
//
// sweep: runs every point of the sweep (core/sweep.h) once per filter, in
// parallel, into the results table of io/results_table.h, resumable from its
// journal (the engine: io/sweep_engine.h). Here: the flags, the progress bar,
// the summary, SIGINT/SIGTERM and the exit code: 0 when every run completed,
// 1 when some did not (their status and message are in the table) or the
// sweep was interrupted or could not be written, 2 for bad input.
// merge: combines the shard files of one sweep into the table a single run
// produces (rows sorted by run index); shards of different sweeps are refused.
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "commands.h"
#include "common.h"
#include "safeqp/core/sweep.h"
#include "safeqp/io/results_table.h"
#include "safeqp/io/sweep_engine.h"
#include "safeqp/io/sweep_loader.h"
#include "sweep_command.h"

namespace safeqp::app {

namespace {

std::atomic<bool> g_stop{false};
extern "C" void OnSweepSignal(int) { g_stop.store(true); }

bool ParseShard(const std::string& s, Shard* out, std::string* error) {
  if (s.empty()) return true;
  int k = 0, n = 0;
  char tail = 0;
  if (std::sscanf(s.c_str(), "%d/%d%c", &k, &n, &tail) != 2 || n < 1 || k < 1 || k > n) {
    *error =
        "--shard " + s + ": expected K/N with 1 <= K <= N (e.g. 1/4 for the first of four parts)";
    return false;
  }
  out->k = k;
  out->n = n;
  return true;
}

void PrintSummary(const SweepHeader& h, const std::vector<RunRecord>& records) {
  std::cout
      << "per filter: runs, completed, collision rate, min_distance [min q05 median q95 max], "
         "max_vstar_rate [median q95 max], goals reached (of agents with goals), deadlocked "
         "agents, mean deadlock time per run (s)\n";
  for (std::size_t f = 0; f < h.filters.size(); ++f) {
    std::vector<double> md, rate;
    long runs = 0, done = 0, coll = 0;
    double goals = 0, goal_agents = 0, deadlocked = 0, deadlock_time = 0;
    for (const RunRecord& r : records) {
      if (r.filter != static_cast<int>(f)) continue;
      ++runs;
      if (r.status != RunStatus::kCompleted) continue;
      ++done;
      for (const auto& x : r.numbers) {
        if (x.first == "min_distance") md.push_back(x.second);
        if (x.first == "max_vstar_rate") rate.push_back(x.second);
        if (x.first == "collision" && x.second > 0.5) ++coll;
        if (x.first == "reached_goal") goals += x.second;
        if (x.first == "goal_agents") goal_agents += x.second;
        if (x.first == "deadlocked_agents") deadlocked += x.second;
      }
      for (const auto& a : r.arrays) {
        if (a.first != "deadlock_time") continue;
        for (double t : a.second) deadlock_time += t;
      }
    }
    std::printf("  %-12s %6ld %6ld  %5.1f %%  [%.4g %.4g %.4g %.4g %.4g]  [%.4g %.4g %.4g]\n",
                h.filters[f].c_str(), runs, done, done ? 100.0 * coll / done : 0.0, Quantile(md, 0),
                Quantile(md, 0.05), Quantile(md, 0.5), Quantile(md, 0.95), Quantile(md, 1),
                Quantile(rate, 0.5), Quantile(rate, 0.95), Quantile(rate, 1));
    if (goal_agents > 0) {
      std::printf("  %-12s goals %.0f / %.0f (%.1f %%)", "", goals, goal_agents,
                  100.0 * goals / goal_agents);
    } else {
      std::printf("  %-12s goals -", "");
    }
    std::printf(", deadlocked %.0f, deadlock time %.3g s\n", deadlocked,
                done ? deadlock_time / done : 0.0);
  }
}

void PrintLine(const std::string& line) { std::cerr << line << "\n"; }

/// The exit code of a sweep or merge, after its summary (unless quiet).
int Conclude(const SweepResult& r, const std::string& output, bool quiet) {
  switch (r.outcome) {
    case SweepOutcome::kBadInput:
      return kExitBadInput;
    case SweepOutcome::kInterrupted:
    case SweepOutcome::kWriteFailed:
      return kExitRunFailed;
    case SweepOutcome::kComplete:
    case SweepOutcome::kRunsFailed:
      break;
  }
  if (!quiet) PrintSummary(r.header, r.records);
  if (r.failed_runs > 0) {
    std::cerr << r.failed_runs << " run(s) did not complete; see status and message in " << output
              << "\n";
  }
  return r.outcome == SweepOutcome::kComplete ? kExitOk : kExitRunFailed;
}

}  // namespace

int RunSweep(const SweepOptions& opt, SweepResult* out) {
  SweepLoadResult loaded = LoadSweepFile(opt.sweep, opt.sets);
  for (const LoadMessage& e : loaded.errors) std::cerr << e.ToString() << "\n";
  if (!loaded.ok()) return kExitBadInput;
  SweepRunOptions run;
  std::string error;
  if (!ParseShard(opt.shard, &run.shard, &error)) {
    std::cerr << error << "\n";
    return kExitBadInput;
  }
  run.output = opt.output;
  run.csv = opt.csv;
  run.jobs = opt.jobs;
  run.threads = opt.threads;
  run.trace.directory = opt.traces;
  run.trace.decimate = opt.decimate;
  run.stop = &g_stop;
  run.report = PrintLine;
  // SIGINT and SIGTERM stop the runs (the finished ones stay in the journal).
  void (*previous_int)(int) = nullptr;
  void (*previous_term)(int) = nullptr;
  run.running = [&](bool running) {
    if (running) {
      previous_int = std::signal(SIGINT, OnSweepSignal);
      previous_term = std::signal(SIGTERM, OnSweepSignal);
    } else {
      std::signal(SIGINT, previous_int);
      std::signal(SIGTERM, previous_term);
    }
  };
  const bool tty = !opt.quiet && ::isatty(STDERR_FILENO);
  bool drew = false;
  if (tty) {
    run.progress = [&drew](long present, long total, long completed_now, double seconds) {
      const double rate = seconds > 0 ? completed_now / seconds : 0.0;
      const long todo = total - (present - completed_now);
      const double eta = rate > 0 ? (todo - completed_now) / rate : 0.0;
      const int width = 30;
      const int fill = total ? static_cast<int>(width * present / total) : width;
      std::fprintf(stderr, "\r[%s%s] %ld/%ld runs, %.1f runs/s, ETA %.0f s ",
                   std::string(fill, '#').c_str(), std::string(width - fill, ' ').c_str(), present,
                   total, rate, eta);
      drew = true;
    };
  }
  g_stop.store(false);
  SweepResult result = ExecuteSweep(loaded.spec, run);
  if (drew) std::fprintf(stderr, "\n");
  if (result.already_finished && !opt.quiet) {
    std::cout << opt.output << ": finished sweep, nothing to compute\n";
  }
  const int code = Conclude(result, opt.output, opt.quiet);
  if (out != nullptr) *out = std::move(result);
  return code;
}

namespace {

struct MergeOptions {
  std::vector<std::string> inputs;
  std::string output;
  std::string csv;
};

int RunMerge(const MergeOptions& opt) {
  return Conclude(MergeSweepShards(opt.inputs, opt.output, opt.csv, PrintLine), opt.output, false);
}

}  // namespace

void AddSweepCommand(CLI::App& app, int* exit_code) {
  auto opt = std::make_shared<SweepOptions>();
  CLI::App* cmd = app.add_subcommand(
      "sweep", "Run a parameter sweep in parallel into an HDF5 results table (resumable)");
  cmd->add_option("sweep", opt->sweep, "Sweep YAML file (schema: scenarios/README.md)")->required();
  cmd->add_option("-o,--output", opt->output, "Output HDF5 results table")->required();
  cmd->add_option("--set", opt->sets,
                  "Override a field of the base scenario for every point, PATH=VALUE with VALUE "
                  "in YAML syntax, e.g. --set simulation.duration=5 (repeatable; not on a path "
                  "an axis sets; part of the sweep's identity)")
      ->allow_extra_args(false);
  cmd->add_option("-j,--jobs", opt->jobs, "Parallel runs (default: cores / --threads; never more)");
  cmd->add_option("--threads", opt->threads,
                  "Threads within each run, for sweeps of many-agent scenes (default 1); results "
                  "do not depend on it");
  cmd->add_option("--shard", opt->shard,
                  "Run only part K of N (K/N, 1 <= K <= N); combine with merge");
  cmd->add_option("--csv", opt->csv, "Also write the table as CSV");
  cmd->add_option("--traces", opt->traces,
                  "Write a trace per run into this directory (off by default)");
  cmd->add_option("--decimate", opt->decimate, "Record every K-th step in --traces files");
  cmd->add_flag("-q,--quiet", opt->quiet, "No progress bar and no summary");
  cmd->callback([opt, exit_code]() { *exit_code = RunSweep(*opt); });

  auto mopt = std::make_shared<MergeOptions>();
  CLI::App* merge = app.add_subcommand(
      "merge", "Combine the shard files of one sweep into the table a single run produces");
  merge->add_option("shards", mopt->inputs, "Shard result files (from sweep --shard K/N)")
      ->required();
  merge->add_option("-o,--output", mopt->output, "Output HDF5 results table")->required();
  merge->add_option("--csv", mopt->csv, "Also write the table as CSV");
  merge->callback([mopt, exit_code]() { *exit_code = RunMerge(*mopt); });
}

}  // namespace safeqp::app
