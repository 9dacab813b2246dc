// safeqp qp SCENARIO.yaml [--json] [--set PATH=VALUE]...: evaluates every filter of the scenario
// once, for every agent at its scenario position, and reports status, v*, d_i, the active
// constraints and, for an infeasible conventional QP, the conflicting ones.
#include <iostream>
#include <memory>
#include <sstream>

#include "commands.h"
#include "common.h"

namespace safeqp::app {

namespace {

struct QpOptions {
  std::string scenario;
  std::vector<std::string> sets;
  bool json = false;
};

std::string Vec(const double* v, int n) {
  std::ostringstream os;
  os << "[";
  for (int a = 0; a < n; ++a) os << (a ? ", " : "") << v[a];
  os << "]";
  return os.str();
}

int RunQp(const QpOptions& opt) {
  std::optional<Scenario> loaded = LoadOrReport(opt.scenario, opt.sets);
  if (!loaded) return kExitBadInput;
  const Scenario& s = *loaded;
  const int n = s.dimension;
  Json json;
  json["scenario"] = s.name;
  Json& filters = json["filters"] = Json::array();
  bool any_failure = false;
  for (size_t fi = 0; fi < s.filters.size(); ++fi) {
    const FilterParams& fp = s.filters[fi];
    std::unique_ptr<SafetyFilter> filter = SafetyFilter::Create(fp, n);
    if (!filter) return kExitBadInput;  // Validate() passed, so unreachable.
    if (!opt.json) std::cout << "filter " << fp.name << " (" << ToString(fp.type) << ")\n";
    Json& fj = filters.emplace_back();
    fj["name"] = fp.name;
    fj["type"] = ToString(fp.type);
    Json& agents = fj["agents"] = Json::array();
    for (size_t ai = 0; ai < s.agents.size(); ++ai) {
      const AgentSpec& agent = s.agents[ai];
      const std::vector<double> nb = s.NeighborsOf(static_cast<int>(ai));
      const std::vector<std::string> names = NeighborNames(s, static_cast<int>(ai));
      const int m = static_cast<int>(names.size());
      FilterWorkspace ws(m, static_cast<int>(filter->basis().rows.rows()));
      FilterState state;
      FilterResult r;
      // v^c at t = 0 and the scenario position (command.velocity exists only
      // for constant commands).
      Eigen::VectorXd v_c(n);
      agent.command.Evaluate(0.0, agent.position.data(), v_c.data());
      filter->Evaluate(agent.position.data(), nb.data(), m, v_c.data(), &state, &ws, &r);
      any_failure = any_failure || r.status == FilterStatus::kSolverFailure;
      Json& aj = agents.emplace_back();
      aj["agent"] = agent.name;
      aj["status"] = ToString(r.status);
      aj["v_star"] = std::vector<double>(r.v_star.data(), r.v_star.data() + n);
      aj["d"] = r.d;
      aj["iterations"] = r.iterations;
      Json& active = aj["active"] = Json::array();
      for (int k = 0; k < r.active.size; ++k) {
        active.push_back(RowName(*filter, names, r.active.index[k]));
      }
      Json& conflict = aj["conflict"] = Json::array();
      for (int k = 0; k < r.conflict.size; ++k) {
        conflict.push_back(RowName(*filter, names, r.conflict.index[k]));
      }
      if (r.singular_neighbor >= 0) aj["singular_with"] = names[r.singular_neighbor];
      if (opt.json) continue;
      std::cout << "  agent " << agent.name << " at " << Vec(agent.position.data(), n)
                << ", v^c = " << Vec(v_c.data(), n) << "\n";
      std::cout << "    status: " << ToString(r.status) << " (" << r.iterations
                << " QP iterations)\n";
      if (r.status == FilterStatus::kInfeasible) {
        std::cout << "    the constraints conflict: no v* satisfies all of\n";
        for (int k = 0; k < r.conflict.size; ++k) {
          const int row = r.conflict.index[k];
          const double* g = ws.G.data() + row * filter->num_vars();
          std::cout << "      " << RowName(*filter, names, row) << ":  " << Vec(g, n)
                    << " . v* <= " << ws.h[row] << "\n";
        }
        std::cout << "    (a combination with weights";
        for (int k = 0; k < r.conflict.size; ++k) std::cout << " " << r.conflict.weight[k];
        std::cout << " sums the left-hand sides to 0 and the right-hand sides below 0)\n";
        continue;
      }
      if (r.status == FilterStatus::kSingular) {
        std::cout << "    position coincides with " << names[r.singular_neighbor] << "\n";
        continue;
      }
      std::cout << "    v* = " << Vec(r.v_star.data(), n) << "  |v*| = " << r.v_star.norm();
      if (fp.type != FilterType::kConventional) std::cout << "  d_i = " << r.d;
      std::cout << "\n    active:";
      if (r.active.size == 0) std::cout << " none";
      for (int k = 0; k < r.active.size; ++k) {
        std::cout << (k ? ", " : " ") << RowName(*filter, names, r.active.index[k]);
      }
      std::cout << "\n";
    }
  }
  if (opt.json) std::cout << DumpJson(json) << "\n";
  return any_failure ? kExitRunFailed : kExitOk;
}

}  // namespace

void AddQpCommand(CLI::App& app, int* exit_code) {
  auto opt = std::make_shared<QpOptions>();
  CLI::App* cmd = app.add_subcommand(
      "qp", "Evaluate every filter once at the scenario's positions and report the QP outcome");
  cmd->add_option("scenario", opt->scenario, "Scenario YAML file")->required();
  cmd->add_flag("--json", opt->json, "Print one JSON object instead of text");
  AddSetOption(cmd, &opt->sets);
  cmd->callback([opt, exit_code]() { *exit_code = RunQp(*opt); });
}

}  // namespace safeqp::app
