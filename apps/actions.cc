// Shared work of map, run and reproduce (see actions.h).
//
// Map file layout (safeqp map):
//   /                      attrs: safeqp_version, scenario_name, scenario (text), source
//   /neighbors             m x 2: positions held fixed (other agents, obstacles), m
//   /<filter>/x, /y        grid coordinates, m
//   /<filter>/v_star       ny x nx x 2, m/s        /<filter>/speed  ny x nx, m/s
//   /<filter>/d            ny x nx                 /<filter>/status ny x nx (FilterStatus)
//   /<filter>/active       ny x nx x 4 QP row indices (-1 padded)
//   /<filter>/outside      ny x nx: 1 where every neighbour is at least D away
//   /<filter> attrs        type, D, D_s, alpha_c, delta, v_c, lipschitz (1/s), lipschitz_p,
//                          lipschitz_q, spacing (m), braking_outside, [n_p, c_A, c_K, c_P]
//   /<filter>/feasible_set (when map.feasible_sets_at is given) point, v_star, vertices
//                          (k x 2, m/s), lines (r x 3: g_x, g_y, c of g.v <= c); attrs d, status
#include "actions.h"

#include <memory>

#include "common.h"
#include "safeqp/core/version.h"
#include "safeqp/io/h5_writer.h"
#include "safeqp/io/trace_writer.h"

namespace safeqp::app {

bool SelectFilters(const Scenario& s, const std::vector<std::string>& names,
                   std::vector<const FilterParams*>* out, std::string* error) {
  out->clear();
  for (const std::string& want : names) {
    bool found = false;
    for (const FilterParams& f : s.filters) found = found || f.name == want;
    if (!found) {
      *error = "--filter " + want + ": no filter of that name; choose from";
      for (const FilterParams& f : s.filters) *error += " " + f.name;
      return false;
    }
  }
  for (const FilterParams& f : s.filters) {
    bool wanted = names.empty();
    for (const std::string& w : names) wanted = wanted || w == f.name;
    if (wanted) out->push_back(&f);
  }
  return true;
}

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
  for (const FilterParams* fpp : filters) {
    const FilterParams& fp = *fpp;
    std::unique_ptr<SafetyFilter> filter = SafetyFilter::Create(fp, 2);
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
      out.Write(f + "/v_star", {2}, fs.result.v_star.data());
      out.Attr(f, "d", fs.result.d);
      out.Attr(f, "status", std::string(ToString(fs.result.status)));
      std::vector<double> verts;
      for (const auto& v : fs.vertices) verts.insert(verts.end(), v.begin(), v.end());
      out.Write(f + "/vertices", {fs.vertices.size(), 2}, verts.data());
      std::vector<double> lines;
      for (const auto& l : fs.lines) lines.insert(lines.end(), l.begin(), l.end());
      out.Write(f + "/lines", {fs.lines.size(), 3}, lines.data());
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

bool RunScenario(const Scenario& s, const std::vector<const FilterParams*>& filters,
                 const std::string& path, const std::atomic<bool>* cancel,
                 std::vector<RunSummary>* summaries, std::string* error, int threads) {
  std::vector<std::string> names;
  for (const FilterParams* f : filters) names.push_back(f->name);
  const SimWorld world = s.BuildWorld();
  H5Writer out(path);
  if (!out.ok()) {
    *error = out.error();
    return false;
  }
  SimulationConfig config = s.simulation;
  config.record_every = ResolveRecordEvery(s, static_cast<int>(filters.size()));
  TraceWriterOptions trace;
  trace.output = s.output;
  trace.record_every_auto = s.record_every_auto;
  for (const FilterParams* fp : filters) {
    std::unique_ptr<SafetyFilter> filter = SafetyFilter::Create(*fp, s.dimension);
    H5TraceSink sink(&out, *fp, trace);
    ExecutionOptions exec;
    exec.threads = threads;
    summaries->push_back(Simulate(world, *filter, config, &sink, cancel, exec));
    if (summaries->back().status == RunStatus::kInterrupted) break;
    if (!out.ok()) break;  // The file failed: simulating the other filters is wasted.
  }
  // Written last, so that `runs` names exactly the run groups the file holds
  // (an interrupted run has its group, the runs after it have none).
  names.resize(summaries->size());
  WriteTraceHeader(&out, s.name, s.text, s.source_path, names, world);
  if (!out.Commit()) {
    *error = out.error();
    return false;
  }
  return true;
}

namespace {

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

}  // namespace

std::string MetricsJson(const RunSummary& r) {
  JsonVisitor jv;
  VisitMetrics(r, &jv);
  return jv.out;
}

std::string MapJson(const MapSummary& m) {
  std::string s = "{\"name\":" + JsonString(m.name) + ",\"type\":" + JsonString(ToString(m.type)) +
                  ",\"lipschitz\":" + JsonNumber(m.lipschitz) + ",\"lipschitz_p\":[" +
                  JsonNumber(m.lipschitz_p[0]) + "," + JsonNumber(m.lipschitz_p[1]) +
                  "],\"lipschitz_q\":[" + JsonNumber(m.lipschitz_q[0]) + "," +
                  JsonNumber(m.lipschitz_q[1]) + "],\"spacing\":" + JsonNumber(m.spacing) +
                  ",\"braking_outside\":" + std::to_string(m.braking_outside);
  if (m.has_feasible_set) {
    s += ",\"feasible_set\":{\"d\":" + JsonNumber(m.feasible_d) +
         ",\"vertices\":" + std::to_string(m.feasible_vertices) + "}";
  }
  return s + "}";
}

}  // namespace safeqp::app
