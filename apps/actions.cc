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
  explicit JsonVisitor(Json* out) : out_(out) {}
  void Scalar(const char* name, double value) override { (*out_)[name] = value; }
  void Integer(const char* name, long value) override { (*out_)[name] = value; }
  void Boolean(const char* name, bool value) override { (*out_)[name] = value; }
  void Text(const char* name, const std::string& value) override { (*out_)[name] = value; }
  void PerAgent(const char* name, const std::vector<double>& value) override {
    (*out_)[name] = value;
  }

 private:
  Json* out_;
};

}  // namespace

void AddMetricsJson(const RunSummary& r, Json* out) {
  JsonVisitor jv(out);
  VisitMetrics(r, &jv);
}

Json MapJson(const MapSummary& m) {
  Json j;
  j["name"] = m.name;
  j["type"] = ToString(m.type);
  j["lipschitz"] = m.lipschitz;
  j["lipschitz_p"] = {m.lipschitz_p[0], m.lipschitz_p[1]};
  j["lipschitz_q"] = {m.lipschitz_q[0], m.lipschitz_q[1]};
  j["spacing"] = m.spacing;
  j["braking_outside"] = m.braking_outside;
  if (m.has_feasible_set)
    j["feasible_set"] = {{"d", m.feasible_d}, {"vertices", m.feasible_vertices}};
  return j;
}

}  // namespace safeqp::app
