// safeqp map SCENARIO.yaml -o OUT.h5 [--filter NAME]... [--grid N] [--json]
//            [--set PATH=VALUE]...
//
// Evaluates filters on the scenario's map grid (SPEC section 6: the map
// Lipschitz figure) and writes the HDF5 layout documented in actions.cc.
#include <iostream>
#include <memory>

#include "actions.h"
#include "commands.h"
#include "common.h"
#include "safeqp/io/output_guard.h"

namespace safeqp::app {

namespace {

struct MapOptions {
  std::string scenario;
  std::vector<std::string> sets;
  std::string output;
  std::vector<std::string> filters;
  int grid = 0;
  bool json = false;
};

int RunMap(const MapOptions& opt) {
  std::optional<Scenario> loaded = LoadOrReport(opt.scenario, opt.sets);
  if (!loaded) return kExitBadInput;
  Scenario& s = *loaded;
  if (opt.grid != 0) {
    if (opt.grid < 2 || opt.grid > 4001) {
      std::cerr << "--grid: must be in [2, 4001] (got " << opt.grid << ")\n";
      return kExitBadInput;
    }
    s.map.grid.nx = s.map.grid.ny = opt.grid;
  }
  if (!s.map.enabled || s.dimension != 2) {
    std::cerr << opt.scenario
              << ": map: the scenario has no 'map' section (a 2-D grid is needed)\n";
    return kExitBadInput;
  }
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
  std::vector<MapSummary> maps;
  if (!WriteMaps(s, filters, opt.output, &maps, &error)) {
    std::cerr << error << "\n";
    return kExitRunFailed;
  }
  if (opt.json) {
    Json json;
    json["scenario"] = s.name;
    json["output"] = opt.output;
    Json& filters_json = json["filters"] = Json::array();
    for (const MapSummary& m : maps) filters_json.push_back(MapJson(m));
    std::cout << DumpJson(json) << "\n";
    return kExitOk;
  }
  for (const MapSummary& m : maps) {
    std::cout << m.name << " (" << ToString(m.type)
              << "): Lipschitz figure max |dv*|/|dp| = " << m.lipschitz << " 1/s between ["
              << m.lipschitz_p[0] << ", " << m.lipschitz_p[1] << "] and [" << m.lipschitz_q[0]
              << ", " << m.lipschitz_q[1] << "], grid spacing " << m.spacing << " m";
    if (m.braking_outside > 0) {
      std::cout << "; " << m.braking_outside << " braking cells outside the D-discs (excluded)";
    }
    std::cout << "\n";
  }
  return kExitOk;
}

}  // namespace

void AddMapCommand(CLI::App& app, int* exit_code) {
  auto opt = std::make_shared<MapOptions>();
  CLI::App* cmd = app.add_subcommand(
      "map", "Evaluate filters on a grid of one agent's positions and write an HDF5 map");
  cmd->add_option("scenario", opt->scenario, "Scenario YAML file with a 'map' section")->required();
  cmd->add_option("-o,--output", opt->output, "Output HDF5 file")->required();
  cmd->add_option("--filter", opt->filters, "Only these filters (by name; repeatable)")
      ->allow_extra_args(false);  // One value per --filter: a later positional is the scenario.
  cmd->add_option("--grid", opt->grid,
                  "Points per axis, overriding the scenario's map.x/map.y counts (2..4001)");
  cmd->add_flag("--json", opt->json, "Print a JSON summary instead of text");
  AddSetOption(cmd, &opt->sets);
  cmd->callback([opt, exit_code]() { *exit_code = RunMap(*opt); });
}

}  // namespace safeqp::app
