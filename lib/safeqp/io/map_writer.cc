#include "safeqp/io/map_writer.h"

#include <cstdint>
#include <memory>

#include "safeqp/core/filter_map.h"
#include "safeqp/core/safety_filter.h"
#include "safeqp/core/version.h"
#include "safeqp/io/h5_writer.h"

namespace safeqp {

bool WriteMaps(const Scenario& s, const std::vector<const FilterParams*>& filters,
               const std::string& path, std::vector<MapSummary>* summaries, std::string* error) {
  const int agent = s.map.agent;
  const std::vector<double> nb = s.NeighborsOf(agent);
  const std::array<double, 2> v_c = {s.agents[agent].command.velocity[0],
                                     s.agents[agent].command.velocity[1]};
  H5Writer out(path);
  out.Attr("/", "safeqp_version", std::string(kVersion));
  out.Attr("/", "scenario_name", s.name);
  out.Attr("/", "scenario", s.text);
  out.Attr("/", "source", s.source_path);
  out.Write("/neighbors", {nb.size() / 2, 2}, nb.data());
  out.Units("/neighbors", "m");
  for (const FilterParams* fpp : filters) {
    const FilterParams& fp = *fpp;
    std::unique_ptr<SafetyFilter> filter = SafetyFilter::Create(fp, 2);
    const FilterMap map = EvaluateMap(*filter, s.map.grid, nb, v_c);
    const std::string g = "/" + fp.name;
    const std::uint64_t nx = map.x.size(), ny = map.y.size();
    out.Group(g);
    out.Write(g + "/x", {nx}, map.x.data());
    out.Units(g + "/x", "m");
    out.Write(g + "/y", {ny}, map.y.data());
    out.Units(g + "/y", "m");
    out.Write(g + "/v_star", {ny, nx, 2}, map.v_star.data());
    out.Units(g + "/v_star", "m/s");
    out.Write(g + "/speed", {ny, nx}, map.speed.data());
    out.Units(g + "/speed", "m/s");
    out.Write(g + "/d", {ny, nx}, map.d.data());
    out.Units(g + "/d", "1");
    out.Write(g + "/status", {ny, nx}, map.status.data());
    out.Units(g + "/status", "1");
    out.Write(g + "/active", {ny, nx, static_cast<std::uint64_t>(kMaxQpVars)}, map.active.data());
    out.Units(g + "/active", "1");
    out.Write(g + "/outside", {ny, nx}, map.outside.data());
    out.Units(g + "/outside", "1");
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
    MapSummary ms;
    ms.name = fp.name;
    ms.type = fp.type;
    ms.lipschitz = map.lipschitz;
    ms.lipschitz_p = map.lipschitz_p;
    ms.lipschitz_q = map.lipschitz_q;
    ms.spacing = map.spacing;
    ms.braking_outside = map.braking_outside;
    if (s.map.has_feasible_point) {
      const FeasibleSet fs =
          ComputeFeasibleSet(*filter, s.map.feasible_point, nb, v_c, s.map.feasible_box);
      const std::string f = g + "/feasible_set";
      out.Group(f);
      out.Write(f + "/point", {2}, s.map.feasible_point.data());
      out.Units(f + "/point", "m");
      out.Write(f + "/v_star", {2}, fs.result.v_star.data());
      out.Units(f + "/v_star", "m/s");
      out.Attr(f, "d", fs.result.d);
      out.Attr(f, "status", std::string(ToString(fs.result.status)));
      std::vector<double> verts;
      for (const auto& v : fs.vertices) verts.insert(verts.end(), v.begin(), v.end());
      out.Write(f + "/vertices", {fs.vertices.size(), 2}, verts.data());
      out.Units(f + "/vertices", "m/s");
      std::vector<double> lines;
      for (const auto& l : fs.lines) lines.insert(lines.end(), l.begin(), l.end());
      out.Write(f + "/lines", {fs.lines.size(), 3}, lines.data());
      // Rows (g_x, g_y, c) of g.v <= c: unit normals and a speed.
      out.Attr(f + "/lines", "units", std::vector<std::string>{"1", "1", "m/s"});
      ms.has_feasible_set = true;
      ms.feasible_d = fs.result.d;
      ms.feasible_vertices = static_cast<int>(fs.vertices.size());
    }
    summaries->push_back(ms);
  }
  if (!out.Commit()) {
    *error = out.error();
    return false;
  }
  return true;
}

}  // namespace safeqp
