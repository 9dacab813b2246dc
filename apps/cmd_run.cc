// safeqp run SCENARIO.yaml -o OUT.h5 [--json] [--set PATH=VALUE]... [--filter NAME]...
//             [--record-every K] [--threads K]
//
// Simulates the scenario once per filter (each a "controller run" from the
// same initial conditions) and writes the HDF5 trace documented in
// io/trace_writer.h. The file is written under a temporary name and renamed
// when complete; on SIGINT/SIGTERM the runs stop, what was computed is kept
// and the file is still renamed (its runs then have status "interrupted").
// Exit code 0 when every run completed (a collision is an outcome, not a
// failure), 1 when a run ended non-finite, interrupted or the file failed, 2
// for bad input, which includes a trace that cannot fit the output's file
// system or a run that cannot fit in memory (io/run_plan.h; checked
// before simulating). Without simulation.record_every or --record-every the
// decimation is chosen to keep the trace small (io/trace_writer.h), with a
// note on stderr when it is not 1.
#include <algorithm>
#include <cmath>
#include <csignal>
#include <iostream>
#include <memory>
#include <thread>

#include "actions.h"
#include "commands.h"
#include "common.h"
#include "safeqp/core/thread_pool.h"
#include "safeqp/io/output_guard.h"
#include "safeqp/io/run_plan.h"
#include "safeqp/io/trace_writer.h"

namespace safeqp::app {

namespace {

struct RunOptions {
  std::string scenario;
  std::string output;
  std::vector<std::string> sets;
  std::vector<std::string> filters;
  int record_every = 0;
  int threads = 0;  // 0: automatic
  bool json = false;
};

std::atomic<bool> g_cancel{false};
extern "C" void OnSignal(int) { g_cancel.store(true); }

void PrintText(const Scenario& s, const RunSummary& r) {
  std::cout << r.run_name << ": " << ToString(r.status);
  if (!r.message.empty()) std::cout << " (" << r.message << ")";
  std::cout << "\n  min_distance " << r.min_distance << " m at t = " << r.min_distance_time
            << " s (" << r.min_distance_pair << "), D = " << s.safety.D << ": "
            << (r.collision ? "COLLISION" : "no collision");
  if (r.collision) {
    std::cout << " first at t = " << r.first_collision_time << " s (" << r.collision_pair << ")";
  }
  std::cout << "\n  max |dv*|/dt_control " << r.max_vstar_rate << " m/s^2 (dt_control "
            << r.dt_control << " s), max |v - v*| " << r.max_tracking_error
            << " m/s, mean |v* - v^c| " << r.mean_command_deviation << " m/s\n";
  std::cout << "  liveness: ";
  if (r.goal_agents > 0) {
    std::cout << "goal reached by " << r.reached_goal << " of " << r.goal_agents << ", ";
  }
  std::cout << "deadlocked " << r.deadlocked_agents << " (" << r.deadlocked_at_end
            << " to the end), braked " << r.braked_agents << " of " << s.agents.size() << "\n";
  for (size_t i = 0; i < s.agents.size() && i < r.agent_max_vstar_rate.size(); ++i) {
    std::cout << "  " << s.agents[i].name << ": max |dv*|/dt " << r.agent_max_vstar_rate[i]
              << ", TV(v*) " << r.vstar_total_variation[i] << ", stall " << r.stall_time[i] << " s";
    if (!std::isnan(r.braking_time[i])) std::cout << ", braking from t = " << r.braking_time[i];
    if (!std::isnan(r.time_to_goal[i])) std::cout << ", goal at t = " << r.time_to_goal[i];
    if (i < r.deadlock_start.size() && !std::isnan(r.deadlock_start[i])) {
      std::cout << ", deadlocked from t = " << r.deadlock_start[i] << " (" << r.deadlock_time[i]
                << " s)";
    }
    std::cout << "\n";
  }
  std::cout << "  QP: " << r.qp_evaluations << " evaluations, mean " << r.qp_mean_iterations
            << " iterations, max " << r.qp_max_iterations << "\n";
}

int RunRun(const RunOptions& opt) {
  std::optional<Scenario> loaded = LoadOrReport(opt.scenario, opt.sets);
  if (!loaded) return kExitBadInput;
  Scenario& s = *loaded;
  if (opt.record_every < 0) {
    std::cerr << "--record-every: must be >= 1\n";
    return kExitBadInput;
  }
  if (opt.record_every > 0) {
    s.simulation.record_every = opt.record_every;
    s.record_every_auto = false;
  }
  if (opt.threads < 0 || opt.threads > kMaxThreads) {
    std::cerr << "--threads: must be an integer in [1, " << kMaxThreads
              << "], or 0 for automatic (got " << opt.threads << ")\n";
    return kExitBadInput;
  }
  // Automatic: one thread per ~500 agents, at most the cores (results do not depend on it).
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const int threads =
      opt.threads > 0 ? opt.threads : std::clamp(static_cast<int>(s.agents.size() / 500), 1, cores);
  std::vector<const FilterParams*> filters;
  std::string error;
  if (!SelectFilters(s, opt.filters, &filters, &error)) {
    std::cerr << opt.scenario << ": " << error << "\n";
    return kExitBadInput;
  }
  if (!CheckOutput(opt.output, ScenarioInputs(opt.scenario, s))) return kExitBadInput;
  const OutputLock lock(opt.output);
  if (!lock.ok()) {
    std::cerr << lock.error() << "\n";
    return kExitBadInput;
  }
  // Refuse what cannot fit on the disk or in memory before simulating.
  const RunPlan plan = PlanRun(s, static_cast<int>(filters.size()), opt.output, threads);
  const std::string problem = RunPlanProblem(plan);
  if (!problem.empty()) {
    std::cerr << opt.scenario << ": " << problem << "\n";
    return kExitBadInput;
  }
  if (s.record_every_auto && plan.record_every != 1) {
    std::cerr << "note: recording once every " << plan.record_every << " steps (every "
              << plan.record_every * s.simulation.dt << " s) keeps the trace within "
              << (kTraceBudgetBytes >> 20) << " MiB before compression; set "
              << "simulation.record_every or --record-every to choose\n";
  }
  g_cancel.store(false);
  const auto previous_int = std::signal(SIGINT, OnSignal);
  const auto previous_term = std::signal(SIGTERM, OnSignal);
  std::vector<RunSummary> runs;
  const bool written = RunScenario(s, filters, opt.output, &g_cancel, &runs, &error, threads);
  std::signal(SIGINT, previous_int);
  std::signal(SIGTERM, previous_term);
  if (!written) {
    std::cerr << error << "\n";
    return kExitRunFailed;
  }
  bool failed = false;
  Json json;
  json["scenario"] = s.name;
  json["output"] = opt.output;
  Json& agents = json["agents"] = Json::array();
  for (const AgentSpec& a : s.agents) agents.push_back(a.name);
  Json& runs_json = json["runs"] = Json::array();
  for (size_t k = 0; k < runs.size(); ++k) {
    const RunSummary& r = runs[k];
    failed = failed || r.status != RunStatus::kCompleted;
    Json& rj = runs_json.emplace_back();
    rj["name"] = r.run_name;
    rj["filter_type"] = ToString(filters[k]->type);
    AddMetricsJson(r, &rj);
    if (!opt.json) PrintText(s, r);
    if (r.status != RunStatus::kCompleted) std::cerr << r.run_name << ": " << r.message << "\n";
  }
  if (opt.json) std::cout << DumpJson(json) << "\n";
  return failed ? kExitRunFailed : kExitOk;
}

}  // namespace

void AddSetOption(CLI::App* cmd, std::vector<std::string>* sets) {
  cmd->add_option("--set", *sets,
                  "Override a scenario field, PATH=VALUE with VALUE in YAML syntax, e.g. "
                  "--set agents[0].position=[-1.5,1.5] --set simulation.dt=0.0005 (repeatable)")
      ->allow_extra_args(false);  // One value per --set: a later positional is the scenario.
}

void AddRunCommand(CLI::App& app, int* exit_code) {
  auto opt = std::make_shared<RunOptions>();
  CLI::App* cmd = app.add_subcommand(
      "run", "Simulate a scenario once per filter and write an HDF5 trace with metrics");
  cmd->add_option("scenario", opt->scenario, "Scenario YAML file")->required();
  cmd->add_option("-o,--output", opt->output, "Output HDF5 trace")->required();
  AddSetOption(cmd, &opt->sets);
  cmd->add_option("--filter", opt->filters, "Only run these filters (by name; repeatable)")
      ->allow_extra_args(false);
  cmd->add_option("--record-every", opt->record_every,
                  "Record every K-th step (overrides simulation.record_every)");
  cmd->add_option("--threads", opt->threads,
                  "Threads for each simulation step (default 0: one per 500 agents, at most "
                  "the cores); results are the same for every value");
  cmd->add_flag("--json", opt->json, "Print a JSON summary of every run instead of text");
  cmd->callback([opt, exit_code]() { *exit_code = RunRun(*opt); });
}

}  // namespace safeqp::app
