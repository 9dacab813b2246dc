// safeqp map SCENARIO.yaml -o OUT.h5 [--filter NAME] [--grid N] [--json]
//
// Evaluates filters on the scenario's map grid (SPEC section 6) and writes
//   /                      attrs: safeqp_version, scenario_name, scenario (text), source
//   /neighbors             m x 2: positions held fixed (other agents, obstacles), m
//   /<filter>/x, /y        grid coordinates, m
//   /<filter>/v_star       ny x nx x 2, m/s        /<filter>/speed  ny x nx, m/s
//   /<filter>/d            ny x nx                 /<filter>/status ny x nx (FilterStatus)
//   /<filter>/active       ny x nx x 4 QP row indices (-1 padded)
//   /<filter>/outside      ny x nx: 1 where every neighbour is at least D away
//   /<filter> attrs        type, D, D_s, delta, lipschitz (1/s), lipschitz_p,
//                          lipschitz_q, spacing (m), braking_outside, v_c, [n_p, c_A, c_K, c_P]
//   /<filter>/feasible_set (when map.feasible_sets_at is given) point, v_star, d,
//                          vertices (k x 2, m/s), lines (r x 3: g_x, g_y, c of g.v <= c)
#include <iostream>
#include <memory>

#include "commands.h"
#include "common.h"
#include "core/filter_map.h"
#include "core/version.h"
#include "io/h5_writer.h"

namespace safeqp::app {

namespace {

struct MapOptions {
  std::string scenario;
  std::string output;
  std::vector<std::string> filters;
  int grid = 0;
  bool json = false;
};

int RunMap(const MapOptions& opt) {
  std::optional<Scenario> loaded = LoadOrReport(opt.scenario);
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
    std::cerr << opt.scenario << ": map: the scenario has no 'map' section (a 2-D grid is needed)\n";
    return kExitBadInput;
  }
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
  const int agent = s.map.agent;
  const std::vector<double> nb = s.NeighborsOf(agent);
  const std::array<double, 2> v_c = {s.agents[agent].command.velocity[0],
                                     s.agents[agent].command.velocity[1]};
  H5Writer out(opt.output);
  out.Attr("/", "safeqp_version", std::string(kVersion));
  out.Attr("/", "scenario_name", s.name);
  out.Attr("/", "scenario", s.text);
  out.Attr("/", "source", s.source_path);
  out.Write("/neighbors", {nb.size() / 2, 2}, nb.data());
  std::string json = "{\"scenario\":" + JsonString(s.name) + ",\"output\":" +
                     JsonString(opt.output) + ",\"filters\":[";
  bool first = true;
  for (const FilterParams& fp : s.filters) {
    if (!opt.filters.empty()) {
      bool wanted = false;
      for (const std::string& w : opt.filters) wanted = wanted || w == fp.name;
      if (!wanted) continue;
    }
    std::unique_ptr<SafetyFilter> filter = SafetyFilter::Create(fp, 2);
    if (!filter) return kExitBadInput;
    const FilterMap map = EvaluateMap(*filter, s.map.grid, nb, v_c);
    const std::string g = "/" + fp.name;
    const std::uint64_t nx = map.x.size(), ny = map.y.size();
    out.Group(g);
    out.Write(g + "/x", {nx}, map.x.data());
    out.Write(g + "/y", {ny}, map.y.data());
    out.Write(g + "/v_star", {ny, nx, 2}, map.v_star.data());
    out.Write(g + "/speed", {ny, nx}, map.speed.data());
    out.Write(g + "/d", {ny, nx}, map.d.data());
    out.Write(g + "/status", {ny, nx}, map.status.data());
    out.Write(g + "/active", {ny, nx, static_cast<std::uint64_t>(kMaxQpVars)}, map.active.data());
    out.Write(g + "/outside", {ny, nx}, map.outside.data());
    out.Attr(g, "type", std::string(ToString(fp.type)));
    out.Attr(g, "D", fp.barrier.D);
    out.Attr(g, "D_s", fp.barrier.D_s);
    out.Attr(g, "alpha_c", fp.barrier.alpha_c);
    out.Attr(g, "delta", fp.delta);
    out.Attr(g, "v_c", std::vector<double>{v_c[0], v_c[1]});
    out.Attr(g, "lipschitz", map.lipschitz);
    out.Attr(g, "lipschitz_p", std::vector<double>{map.lipschitz_p[0], map.lipschitz_p[1]});
    out.Attr(g, "lipschitz_q", std::vector<double>{map.lipschitz_q[0], map.lipschitz_q[1]});
    out.Attr(g, "spacing", map.spacing);
    out.Attr(g, "braking_outside", static_cast<std::int64_t>(map.braking_outside));
    if (fp.type == FilterType::kRprf) {
      out.Attr(g, "n_p", static_cast<std::int64_t>(filter->basis().rows.rows()));
      out.Attr(g, "c_A", filter->basis().c_A);
      out.Attr(g, "c_K", fp.c_K);
      out.Attr(g, "c_P", fp.c_P);
    }
    std::string fs_json;
    if (s.map.has_feasible_point) {
      const FeasibleSet fs =
          ComputeFeasibleSet(*filter, s.map.feasible_point, nb, v_c, s.map.feasible_box);
      const std::string f = g + "/feasible_set";
      out.Group(f);
      out.Write(f + "/point", {2}, s.map.feasible_point.data());
      out.Write(f + "/v_star", {2}, fs.result.v_star.data());
      out.Attr(f, "d", fs.result.d);
      out.Attr(f, "status", std::string(ToString(fs.result.status)));
      std::vector<double> verts;
      for (const auto& v : fs.vertices) verts.insert(verts.end(), v.begin(), v.end());
      out.Write(f + "/vertices", {fs.vertices.size(), 2}, verts.data());
      std::vector<double> lines;
      for (const auto& l : fs.lines) lines.insert(lines.end(), l.begin(), l.end());
      out.Write(f + "/lines", {fs.lines.size(), 3}, lines.data());
      fs_json = ",\"feasible_set\":{\"d\":" + JsonNumber(fs.result.d) +
                ",\"vertices\":" + std::to_string(fs.vertices.size()) + "}";
    }
    if (!opt.json) {
      std::cout << fp.name << " (" << ToString(fp.type) << "): Lipschitz figure max |dv*|/|dp| = "
                << map.lipschitz << " 1/s between [" << map.lipschitz_p[0] << ", "
                << map.lipschitz_p[1] << "] and [" << map.lipschitz_q[0] << ", "
                << map.lipschitz_q[1] << "], grid spacing " << map.spacing << " m";
      if (map.braking_outside > 0) {
        std::cout << "; " << map.braking_outside << " braking cells outside the D-discs (excluded)";
      }
      std::cout << "\n";
    }
    json += std::string(first ? "" : ",") + "{\"name\":" + JsonString(fp.name) +
            ",\"type\":" + JsonString(ToString(fp.type)) +
            ",\"lipschitz\":" + JsonNumber(map.lipschitz) + ",\"lipschitz_p\":[" +
            JsonNumber(map.lipschitz_p[0]) + "," + JsonNumber(map.lipschitz_p[1]) +
            "],\"lipschitz_q\":[" + JsonNumber(map.lipschitz_q[0]) + "," +
            JsonNumber(map.lipschitz_q[1]) + "],\"spacing\":" + JsonNumber(map.spacing) +
            ",\"braking_outside\":" + std::to_string(map.braking_outside) + fs_json + "}";
    first = false;
  }
  json += "]}";
  if (!out.Commit()) {
    std::cerr << out.error() << "\n";
    return kExitRunFailed;
  }
  if (opt.json) std::cout << json << "\n";
  return kExitOk;
}

}  // namespace

void AddMapCommand(CLI::App& app, int* exit_code) {
  auto opt = std::make_shared<MapOptions>();
  CLI::App* cmd = app.add_subcommand(
      "map", "Evaluate filters on a grid of one agent's positions and write an HDF5 map");
  cmd->add_option("scenario", opt->scenario, "Scenario YAML file with a 'map' section")->required();
  cmd->add_option("-o,--output", opt->output, "Output HDF5 file")->required();
  cmd->add_option("--filter", opt->filters, "Only these filters (by name; repeatable)");
  cmd->add_option("--grid", opt->grid,
                  "Points per axis, overriding the scenario's map.x/map.y counts (2..4001)");
  cmd->add_flag("--json", opt->json, "Print a JSON summary instead of text");
  cmd->callback([opt, exit_code]() { *exit_code = RunMap(*opt); });
}

}  // namespace safeqp::app
