// Shared work of map, run and reproduce (see actions.h); the map file's layout and
// writer are in lib/safeqp/io/map_writer.h.
#include "actions.h"

#include <memory>

#include "common.h"
#include "safeqp/io/h5_writer.h"
#include "safeqp/io/map_writer.h"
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
