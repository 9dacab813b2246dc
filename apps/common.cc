#include "common.h"

#include <cmath>
#include <cstdio>
#include <iostream>

#include "safeqp/io/output_guard.h"
#include "safeqp/io/scenario_loader.h"

namespace safeqp::app {

std::optional<Scenario> LoadOrReport(const std::string& path,
                                     const std::vector<std::string>& sets) {
  LoadResult r = LoadScenarioFile(path, sets);
  for (const LoadMessage& w : r.warnings) std::cerr << w.ToString() << "\n";
  for (const LoadMessage& e : r.errors) std::cerr << e.ToString() << "\n";
  if (!r.ok()) return std::nullopt;
  return std::move(r.scenario);
}

std::vector<std::string> ScenarioInputs(const std::string& path, const Scenario& s) {
  std::vector<std::string> out = {path};
  for (const AgentSpec& a : s.agents) {
    if (!a.actuation.model_file.empty()) out.push_back(a.actuation.model_file);
  }
  return out;
}

bool CheckOutput(const std::string& output, const std::vector<std::string>& inputs,
                 const std::string& option) {
  const std::string problem = OutputPathProblem(output, inputs, option);
  if (problem.empty()) return true;
  std::cerr << problem << "\n";
  return false;
}

std::vector<std::string> NeighborNames(const Scenario& s, int agent) {
  std::vector<std::string> out;
  for (size_t i = 0; i < s.agents.size(); ++i) {
    if (static_cast<int>(i) == agent) continue;
    out.push_back("agent " + s.agents[i].name);
  }
  for (const ObstacleSpec& o : s.obstacles) out.push_back("obstacle " + o.name);
  return out;
}

std::string RowName(const SafetyFilter& filter, const std::vector<std::string>& neighbors,
                    int row) {
  const int m = static_cast<int>(neighbors.size());
  switch (filter.params().type) {
    case FilterType::kConventional:
      return row < m ? neighbors[row] : "row " + std::to_string(row);
    case FilterType::kRp:
      if (row < m) return neighbors[row];
      return row == m ? "d_i >= 0" : "d_i <= delta";
    case FilterType::kRprf: {
      const int n_p = static_cast<int>(filter.basis().rows.rows());
      if (row < n_p) return "A^r row " + std::to_string(row + 1);
      return row == n_p ? "d_i >= 0" : "d_i <= delta";
    }
  }
  return "row " + std::to_string(row);
}

}  // namespace safeqp::app
