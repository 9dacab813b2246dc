// Built against the installed package only: loads a scenario (default: the
// installed scenarios/paper/sec6b.yaml) and evaluates every filter for every
// agent at its scenario position with the command at t = 0. Prints one JSON
// object with the fields of `safeqp qp --json` it computes, which the package
// test compares against:
//   {"version":..,"scenario":..,"filters":[{"name":..,"agents":[{"agent":..,
//    "status":..,"v_star":[..],"d":..}]}],"verify":{"model":..,"passes":..}}
// ("verify": the installed Crazyflie model, with the identification module).
// The JSON is the consumer's own (nlohmann-json): the package does not export
// safeqp's JSON writer.
#include <safeqp/core/safety_filter.h>
#include <safeqp/core/version.h>
#include <safeqp/io/scenario_loader.h>

#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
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
  nlohmann::ordered_json out;
  out["version"] = safeqp::kVersion;
  out["scenario"] = s.name;
  nlohmann::ordered_json& filters = out["filters"] = nlohmann::ordered_json::array();
  const int n = s.dimension;
  for (const safeqp::FilterParams& fp : s.filters) {
    const std::unique_ptr<safeqp::SafetyFilter> filter = safeqp::SafetyFilter::Create(fp, n);
    if (!filter) return 2;
    nlohmann::ordered_json& fj = filters.emplace_back();
    fj["name"] = fp.name;
    nlohmann::ordered_json& agents = fj["agents"] = nlohmann::ordered_json::array();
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
      agents.push_back({{"agent", agent.name},
                        {"status", safeqp::ToString(r.status)},
                        {"v_star", std::vector<double>(r.v_star.data(), r.v_star.data() + n)},
                        {"d", r.d}});
    }
  }
#ifdef CONSUMER_WITH_IDENT
  const std::string model = std::string(SAFEQP_DATA) + "/scenarios/models/crazyflie.yaml";
  safeqp::ident::LinearModelFile mf;
  std::vector<safeqp::LoadMessage> errors;
  if (!safeqp::ident::ReadModelFile(model, &mf, &errors)) {
    for (const safeqp::LoadMessage& e : errors) std::cerr << e.ToString() << "\n";
    return 2;
  }
  const safeqp::ident::VerifyReport v = safeqp::ident::VerifyLinearModel(mf.A, mf.B, mf.C);
  out["verify"] = {{"model", mf.name}, {"passes", v.passes()}};
#endif
  std::cout << out.dump() << "\n";
  return 0;
}
