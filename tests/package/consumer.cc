// Built against the installed package only: loads a scenario (default: the
// installed scenarios/paper/sec6b.yaml) and evaluates every filter for every
// agent at its scenario position with the command at t = 0. Prints one JSON
// object with the fields of `safeqp qp --json` it computes, which the package
// test compares against:
//   {"version":..,"scenario":..,"filters":[{"name":..,"agents":[{"agent":..,
//    "status":..,"v_star":[..],"d":..}]}],"verify":{"model":..,"passes":..}}
// ("verify": the installed Crazyflie model, with the identification module).
#include <safeqp/core/json.h>
#include <safeqp/core/safety_filter.h>
#include <safeqp/core/version.h>
#include <safeqp/io/scenario_loader.h>

#include <iostream>
#include <memory>
#include <string>
#include <vector>
#ifdef CONSUMER_WITH_IDENT
#include <safeqp/ident/model_file.h>
#include <safeqp/ident/verify.h>
#endif

int main(int argc, char** argv) {
  const std::string path =
      argc > 1 ? argv[1] : std::string(SAFEQP_DATA) + "/scenarios/paper/sec6b.yaml";
  const safeqp::LoadResult loaded = safeqp::LoadScenarioFile(path);
  for (const safeqp::LoadMessage& e : loaded.errors) std::cerr << e.ToString() << "\n";
  if (!loaded.ok()) return 2;
  const safeqp::Scenario& s = loaded.scenario;
  std::cout << "{\"version\":" << safeqp::JsonString(safeqp::kVersion)
            << ",\"scenario\":" << safeqp::JsonString(s.name) << ",\"filters\":[";
  const int n = s.dimension;
  for (std::size_t f = 0; f < s.filters.size(); ++f) {
    const safeqp::FilterParams& fp = s.filters[f];
    const std::unique_ptr<safeqp::SafetyFilter> filter = safeqp::SafetyFilter::Create(fp, n);
    if (!filter) return 2;
    std::cout << (f ? "," : "") << "{\"name\":" << safeqp::JsonString(fp.name) << ",\"agents\":[";
    for (std::size_t i = 0; i < s.agents.size(); ++i) {
      const safeqp::AgentSpec& agent = s.agents[i];
      const std::vector<double> nb = s.NeighborsOf(static_cast<int>(i));
      const int m = static_cast<int>(nb.size()) / n;
      safeqp::FilterWorkspace ws(m, static_cast<int>(filter->basis().rows.rows()));
      safeqp::FilterState state;
      safeqp::FilterResult r;
      Eigen::VectorXd v_c(n);
      agent.command.Evaluate(0.0, agent.position.data(), v_c.data());
      filter->Evaluate(agent.position.data(), nb.data(), m, v_c.data(), &state, &ws, &r);
      std::cout << (i ? "," : "") << "{\"agent\":" << safeqp::JsonString(agent.name)
                << ",\"status\":" << safeqp::JsonString(safeqp::ToString(r.status))
                << ",\"v_star\":[";
      for (int a = 0; a < n; ++a) std::cout << (a ? "," : "") << safeqp::JsonNumber(r.v_star[a]);
      std::cout << "],\"d\":" << safeqp::JsonNumber(r.d) << "}";
    }
    std::cout << "]}";
  }
  std::cout << "]";
#ifdef CONSUMER_WITH_IDENT
  const std::string model = std::string(SAFEQP_DATA) + "/scenarios/models/crazyflie.yaml";
  safeqp::ident::LinearModelFile mf;
  std::vector<safeqp::LoadMessage> errors;
  if (!safeqp::ident::ReadModelFile(model, &mf, &errors)) {
    for (const safeqp::LoadMessage& e : errors) std::cerr << e.ToString() << "\n";
    return 2;
  }
  const safeqp::ident::VerifyReport v = safeqp::ident::VerifyLinearModel(mf.A, mf.B, mf.C);
  std::cout << ",\"verify\":{\"model\":" << safeqp::JsonString(mf.name)
            << ",\"passes\":" << (v.passes() ? "true" : "false") << "}";
#endif
  std::cout << "}\n";
  return 0;
}
