#include "common.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <system_error>

#include "safeqp/io/output_guard.h"
#include "safeqp/io/scenario_loader.h"

#ifndef SAFEQP_DATA_DIR_FROM_BIN
#define SAFEQP_DATA_DIR_FROM_BIN "../share/safeqp"
#endif

namespace safeqp::app {

std::optional<Scenario> LoadOrReport(const std::string& path,
                                     const std::vector<std::string>& sets) {
  LoadResult r = LoadScenarioFile(path, sets);
  for (const LoadMessage& w : r.warnings) std::cerr << w.ToString() << "\n";
  for (const LoadMessage& e : r.errors) std::cerr << e.ToString() << "\n";
  if (!r.ok()) return std::nullopt;
  return std::move(r.scenario);
}

namespace {

// The executable's folder, resolved through symbolic links ("" when unknown).
std::filesystem::path ExecutableDir() {
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::canonical("/proc/self/exe", ec);
  return ec ? std::filesystem::path() : exe.parent_path();
}

}  // namespace

std::string DataDir() {
  if (const char* env = std::getenv("SAFEQP_DATA_DIR"); env != nullptr && *env != '\0') return env;
  const std::filesystem::path dir = ExecutableDir();
  const std::filesystem::path installed = (dir / SAFEQP_DATA_DIR_FROM_BIN).lexically_normal();
  std::error_code ec;
#ifdef SAFEQP_BUILD_EXE_DIR
  // The build tree's executable reads the sources' data unless the tree was
  // installed over itself.
  if (!std::filesystem::is_directory(installed / "scenarios", ec) &&
      std::filesystem::equivalent(dir, SAFEQP_BUILD_EXE_DIR, ec)) {
    return SAFEQP_BUILD_SOURCE_DIR;
  }
#endif
  return installed.string();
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
