// safeqp run SCENARIO.yaml -o OUT.h5 [--json] [--set PATH=VALUE]... [--filter NAME]...
//             [--record-every K]
//
// Simulates the scenario once per filter (each a "controller run" from the
// same initial conditions) and writes the HDF5 trace documented in
// io/trace_writer.h. The file is written under a temporary name and renamed
// when complete; on SIGINT/SIGTERM the runs stop, what was computed is kept
// and the file is still renamed (its runs then have status "interrupted").
// Exit code 0 when every run completed (a collision is an outcome, not a
// failure), 1 when a run ended non-finite, interrupted or the file failed, 2
// for bad input.
#include <csignal>
#include <iostream>
#include <memory>

#include "commands.h"
#include "common.h"
#include "io/h5_writer.h"
#include "io/trace_writer.h"

namespace safeqp::app {

namespace {

struct RunOptions {
  std::string scenario;
  std::string output;
  std::vector<std::string> sets;
  std::vector<std::string> filters;
  int record_every = 0;
  bool json = false;
};

std::atomic<bool> g_cancel{false};
extern "C" void OnSignal(int) { g_cancel.store(true); }

class JsonVisitor final : public MetricVisitor {
 public:
  std::string out;
  void Scalar(const char* name, double value) override { Add(name, JsonNumber(value)); }
  void Integer(const char* name, long value) override { Add(name, std::to_string(value)); }
  void Boolean(const char* name, bool value) override { Add(name, value ? "true" : "false"); }
  void Text(const char* name, const std::string& value) override { Add(name, JsonString(value)); }
  void PerAgent(const char* name, const std::vector<double>& value) override {
    std::string s = "[";
    for (size_t i = 0; i < value.size(); ++i) s += (i ? "," : "") + JsonNumber(value[i]);
    Add(name, s + "]");
  }

 private:
  void Add(const char* name, const std::string& v) {
    out += (out.empty() ? "" : ",") + JsonString(name) + ":" + v;
  }
};

void PrintText(const Scenario& s, const RunSummary& r) {
  std::cout << r.run_name << ": " << r.status;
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
  for (size_t i = 0; i < s.agents.size(); ++i) {
    std::cout << "  " << s.agents[i].name << ": max |dv*|/dt " << r.agent_max_vstar_rate[i]
              << ", TV(v*) " << r.vstar_total_variation[i] << ", stall " << r.stall_time[i] << " s";
    if (!std::isnan(r.braking_time[i])) std::cout << ", braking from t = " << r.braking_time[i];
    if (!std::isnan(r.time_to_goal[i])) std::cout << ", goal at t = " << r.time_to_goal[i];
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
  if (opt.record_every > 0) s.simulation.record_every = opt.record_every;
  std::vector<const FilterParams*> runs;
  for (const std::string& want : opt.filters) {
    bool found = false;
    for (const FilterParams& f : s.filters) found = found || f.name == want;
    if (!found) {
      std::cerr << opt.scenario << ": --filter " << want << ": no filter of that name; choose from";
      for (const FilterParams& f : s.filters) std::cerr << " " << f.name;
      std::cerr << "\n";
      return kExitBadInput;
    }
  }
  std::vector<std::string> names;
  for (const FilterParams& f : s.filters) {
    bool wanted = opt.filters.empty();
    for (const std::string& w : opt.filters) wanted = wanted || w == f.name;
    if (wanted) {
      runs.push_back(&f);
      names.push_back(f.name);
    }
  }
  const SimWorld world = s.BuildWorld();
  H5Writer out(opt.output);
  if (!out.ok()) {
    std::cerr << out.error() << "\n";
    return kExitRunFailed;
  }
  WriteTraceHeader(&out, s.name, s.text, s.source_path, names, world);
  g_cancel.store(false);
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  bool failed = false;
  std::string json = "{\"scenario\":" + JsonString(s.name) + ",\"output\":" +
                     JsonString(opt.output) + ",\"agents\":[";
  for (size_t i = 0; i < s.agents.size(); ++i) json += (i ? "," : "") + JsonString(s.agents[i].name);
  json += "],\"runs\":[";
  for (size_t k = 0; k < runs.size(); ++k) {
    std::unique_ptr<SafetyFilter> filter = SafetyFilter::Create(*runs[k], s.dimension);
    H5TraceSink sink(&out, *runs[k]);
    const RunSummary r = Simulate(world, *filter, s.simulation, &sink, &g_cancel);
    failed = failed || r.status != "completed";
    JsonVisitor jv;
    VisitMetrics(r, &jv);
    json += std::string(k ? "," : "") + "{\"name\":" + JsonString(r.run_name) +
            ",\"filter_type\":" + JsonString(ToString(runs[k]->type)) + "," + jv.out + "}";
    if (!opt.json) PrintText(s, r);
    if (r.status == "interrupted") break;
  }
  json += "]}";
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  if (!out.Commit()) {
    std::cerr << out.error() << "\n";
    return kExitRunFailed;
  }
  if (opt.json) std::cout << json << "\n";
  return failed ? kExitRunFailed : kExitOk;
}

}  // namespace

void AddRunCommand(CLI::App& app, int* exit_code) {
  auto opt = std::make_shared<RunOptions>();
  CLI::App* cmd = app.add_subcommand(
      "run", "Simulate a scenario once per filter and write an HDF5 trace with metrics");
  cmd->add_option("scenario", opt->scenario, "Scenario YAML file")->required();
  cmd->add_option("-o,--output", opt->output, "Output HDF5 trace")->required();
  cmd->add_option("--set", opt->sets,
                  "Override a scenario field, PATH=VALUE with VALUE in YAML syntax, e.g. "
                  "--set agents[0].position=[-1.5,1.5] --set simulation.dt=0.0005 (repeatable)");
  cmd->add_option("--filter", opt->filters, "Only run these filters (by name; repeatable)");
  cmd->add_option("--record-every", opt->record_every,
                  "Record every K-th step (overrides simulation.record_every)");
  cmd->add_flag("--json", opt->json, "Print a JSON summary of every run instead of text");
  cmd->callback([opt, exit_code]() { *exit_code = RunRun(*opt); });
}

}  // namespace safeqp::app
