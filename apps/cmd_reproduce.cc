// safeqp reproduce -o DIR [--scenarios DIR] [--tools DIR] [--no-plots]
//
// Reproduces the paper's results (SPEC section 5) into DIR:
//   example1.txt/.json       Example 1: the conventional QP is infeasible, with the conflict
//   example{2,3}.h5          maps (grid of the scenario) and example{2,3}_grid{N}.json for
//                            N = 151, 301, 601 (the Lipschitz figure against grid spacing)
//   sec6b.h5, sec6c.h5       traces of Sec. VI-B and VI-C with RP and RPRF (+ .json metrics)
//   crazyflie_identified{,_diagonal}.{yaml,json,h5}
//                            Sec. VI-A (with the identification module): the actuation model
//                            identified from the paper's flight log (coupled, per axis), its
//                            reports, the validation fit beside the paper's model, and
//                            *_sec6b_start.{sweep.yaml,h5}: the Sec. VI-B start positions of
//                            sweeps/sec6b_start_small.yaml flown with it
//   *.png, *.gif             figures, drawn by tools/plot_map.py, plot_trace.py, plot_sweep.py;
//                            sec6b.gif, sec6c.gif animations by tools/animate_trace.py;
//                            *_figures.json: the numbers each figure draws (the tools' --json)
//   summary.md               the table of numbers behind each claim, with a verdict
//   claims.json              every claim: section, what, evidence, verdict, thresholds
//                            (io/claims_json.h)
// Exit code 0 when everything ran and every claim holds, 1 otherwise.
#include <sys/stat.h>
#include <unistd.h>

#include <climits>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>

#include "actions.h"
#include "commands.h"
#include "common.h"
#include "safeqp/core/paper_claims.h"
#include "safeqp/core/version.h"
#include "safeqp/io/claims_json.h"
#include "safeqp/io/results_table.h"
#include "safeqp/io/scenario_loader.h"
#include "safeqp/io/sweep_engine.h"
#include "safeqp/io/sweep_loader.h"
#ifdef SAFEQP_WITH_IDENT
#include "safeqp/ident/identify.h"
#include "safeqp/ident/paper_claims.h"
#include "safeqp/ident/replay.h"
#endif

namespace safeqp::app {

namespace {

struct ReproduceOptions {
  std::string out;
  std::string scenarios = DataDir() + "/scenarios";
  std::string tools = DataDir() + "/tools";
  std::string identification = DataDir() + "/identification";
  bool plots = true;
};

std::string Fmt(double v, int prec = 4) { return ClaimNumber(v, prec); }

/// A count in words ("one".."ten", then digits).
std::string CountWord(std::size_t n) {
  const char* words[] = {"no",  "one",   "two",   "three", "four", "five",
                         "six", "seven", "eight", "nine",  "ten"};
  return n < sizeof words / sizeof words[0] ? words[n] : std::to_string(n);
}

/// "one quadrotor", "three quadrotors".
std::string Count(std::size_t n, const std::string& noun) {
  return CountWord(n) + " " + noun + (n == 1 ? "" : "s");
}

bool WriteFile(const std::string& path, const std::string& text) {
  std::ofstream f(path);
  f << text;
  return static_cast<bool>(f);
}

/// The run of the first filter of type `type` (runs[k] is filters[k]'s).
std::optional<RunSummary> RunOfType(const std::vector<const FilterParams*>& filters,
                                    const std::vector<RunSummary>& runs, FilterType type) {
  for (std::size_t k = 0; k < filters.size() && k < runs.size(); ++k) {
    if (filters[k]->type == type) return runs[k];
  }
  return std::nullopt;
}

void PrintLine(const std::string& line) { std::cerr << line << "\n"; }

/// Runs a sweep from scratch into `output` and counts collisions per filter
/// from the engine's records (filter types from the sweep's base scenario,
/// whose safety parameters go to `safety`).
bool RunCountingSweep(const std::string& sweep, const std::string& output,
                      std::vector<SweepCount>* counts, SweepSpec* swept = nullptr,
                      BarrierParams* safety = nullptr) {
  const SweepLoadResult loaded = LoadSweepFile(sweep);
  for (const LoadMessage& e : loaded.errors) PrintLine(e.ToString());
  if (!loaded.ok()) return false;
  if (swept != nullptr) *swept = loaded.spec;
  std::remove(output.c_str());
  std::remove((output + ".journal").c_str());
  SweepRunOptions run;
  run.output = output;
  run.report = PrintLine;
  const SweepResult r = ExecuteSweep(loaded.spec, run);
  if (r.outcome != SweepOutcome::kComplete) return false;
  const SweepSpec& spec = loaded.spec;
  const LoadResult base =
      LoadScenarioText(spec.base_text, spec.base_path, spec.ScenarioOverrides(0));
  if (safety != nullptr) *safety = base.scenario.safety;
  counts->assign(r.header.filters.size(), SweepCount{});
  for (std::size_t f = 0; f < r.header.filters.size(); ++f) {
    SweepCount& c = (*counts)[f];
    c.filter = r.header.filters[f];
    c.worst = INFINITY;
    for (const FilterParams& fp : base.scenario.filters) {
      if (fp.name == c.filter) c.type = fp.type;
    }
  }
  for (const RunRecord& rec : r.records) {
    SweepCount& c = (*counts)[rec.filter];
    ++c.runs;
    for (const auto& x : rec.numbers) {
      if (x.first == "collision" && x.second > 0.5) ++c.collisions;
      if (x.first == "min_distance") c.worst = std::min(c.worst, x.second);
    }
  }
  return true;
}

void WriteCounts(const std::vector<SweepCount>& counts, std::ostream& md) {
  md << "| filter | runs | collisions | smallest min distance (m) |\n|---|---|---|---|\n";
  for (const SweepCount& c : counts) {
    md << "| " << c.filter << " | " << c.runs << " | " << c.collisions << " | " << Fmt(c.worst)
       << " |\n";
  }
  md << "\n";
}

/// The text of sweep file `sweep` with one more single-value axis (`path` =
/// `value`, YAML text) and its base made absolute, to be written anywhere: the
/// same points (the new axis is last, so point numbers and seeds are kept).
bool SweepWithAxis(const std::string& sweep, const std::string& path, const std::string& value,
                   std::string* text, std::string* why) {
  const SweepLoadResult r = LoadSweepFile(sweep);
  if (!r.ok()) {
    *why = r.errors[0].ToString();
    return false;
  }
  if (!r.spec.random.empty()) {
    *why = sweep + ": a sweep with random parameters cannot take another axis here";
    return false;
  }
  // Texts are written as JSON strings, which YAML reads as double-quoted scalars.
  auto axis = [](const std::string& p, const std::vector<std::string>& values) {
    std::string a = "{path: " + DumpJson(Json(p)) + ", values: [";
    for (std::size_t k = 0; k < values.size(); ++k)
      a += (k ? ", " : "") + values[k];  // YAML flow text.
    return a + "]}";
  };
  char resolved[PATH_MAX];
  const std::string& base = r.spec.base_path;
  std::ostringstream os;
  os << "# Written by safeqp reproduce: " << sweep << " with " << path << " = " << value << ".\n"
     << "base: " << DumpJson(Json(::realpath(base.c_str(), resolved) ? resolved : base)) << "\n"
     << "seed: " << r.spec.seed << "\n";
  if (!r.spec.filters.empty()) {
    os << "filters: [";
    for (std::size_t k = 0; k < r.spec.filters.size(); ++k)
      os << (k ? ", " : "") << DumpJson(Json(r.spec.filters[k]));
    os << "]\n";
  }
  os << "axes:\n";
  for (const SweepAxis& a : r.spec.axes) {
    if (a.paths.size() == 1) {
      os << "  - " << axis(a.paths[0], a.values[0]) << "\n";
    } else {
      os << "  - zip:\n";
      for (std::size_t k = 0; k < a.paths.size(); ++k)
        os << "      - " << axis(a.paths[k], a.values[k]) << "\n";
    }
  }
  os << "  - " << axis(path, {value}) << "\n";
  *text = os.str();
  return true;
}

/// How a section's computation ended.
enum class SectionOutcome {
  kOk,        ///< Figures computed (claims may still fail).
  kBadInput,  ///< A scenario did not load: reproduce stops (exit 2).
  kFailed,    ///< A file could not be written: reproduce stops (exit 1).
};

// ---- Example 1: the conventional QP at the agent's position.
struct Example1Section {
  double D_s = 0;  ///< The scenario's safety.D_s, m.
  Example1Figures figures;
  std::string conflict;  ///< Names of the conflicting rows, ", "-separated.
  std::vector<Claim> claims;
};

SectionOutcome ComputeExample1(const std::string& paper, Example1Section* out) {
  std::optional<Scenario> ex1 = LoadOrReport(paper + "example1.yaml");
  if (!ex1) return SectionOutcome::kBadInput;
  const Scenario& s = *ex1;
  out->D_s = s.safety.D_s;
  out->figures.agent = s.agents[0].name;
  out->figures.position.assign(s.agents[0].position.data(),
                               s.agents[0].position.data() + s.agents[0].position.size());
  std::unique_ptr<SafetyFilter> f = SafetyFilter::Create(s.filters[0], s.dimension);
  const std::vector<double> nb = s.NeighborsOf(0);
  const std::vector<std::string> names = NeighborNames(s, 0);
  FilterWorkspace ws(static_cast<int>(names.size()), 0);
  FilterState st;
  FilterResult r;
  f->Evaluate(s.agents[0].position.data(), nb.data(), static_cast<int>(names.size()),
              s.agents[0].command.velocity.data(), &st, &ws, &r);
  for (int k = 0; k < r.conflict.size; ++k) {
    out->conflict += (k ? ", " : "") + RowName(*f, names, r.conflict.index[k]);
  }
  out->figures.ran = true;
  out->figures.status = r.status;
  out->figures.conflicting_rows = r.conflict.size;
  out->claims = Example1Claims(out->figures);
  return SectionOutcome::kOk;
}

void WriteExample1(const ReproduceOptions& opt, const Example1Section& e, std::ostream& md) {
  const char* status = ToString(e.figures.status);
  md << "## Example 1: conventional QP with the margin extended to D_s = " << Fmt(e.D_s) << "\n\n"
     << "At " << e.figures.agent << " = " << PositionText(e.figures.position) << " the QP is **"
     << status << "**; conflicting constraints: " << (e.conflict.empty() ? "none" : e.conflict)
     << ".\n\n";
  WriteFile(opt.out + "/example1.txt",
            std::string("status: ") + status + "\nconflicting constraints: " + e.conflict + "\n");
  WriteFile(opt.out + "/example1.json",
            DumpJson({{"status", status}, {"conflict", e.conflict}}) + "\n");
}

// ---- Examples 2 and 3: maps and the Lipschitz figure against grid spacing.
struct MapsSection {
  struct Level {
    std::string scenario;
    int grid = 0;
    std::vector<MapSummary> maps;
  };
  std::vector<Level> levels;  ///< Per scenario, grids 151, 301, 601.
  std::vector<Claim> claims;
};

SectionOutcome ComputeMaps(const ReproduceOptions& opt, const std::string& paper,
                           MapsSection* out) {
  std::optional<MapGrowth> rp, rprf;  // RP's of Example 2, RPRF's of Example 3 (the last of each).
  for (const std::string ex : {"example2", "example3"}) {
    std::optional<Scenario> s = LoadOrReport(paper + ex + ".yaml");
    if (!s) return SectionOutcome::kBadInput;
    std::vector<const FilterParams*> filters;
    std::string error;
    SelectFilters(*s, {}, &filters, &error);
    std::vector<MapSummary> maps;
    if (!WriteMaps(*s, filters, opt.out + "/" + ex + ".h5", &maps, &error)) {
      std::cerr << error << "\n";
      return SectionOutcome::kFailed;
    }
    const std::size_t first = out->levels.size();
    for (const int n : {151, 301, 601}) {
      Scenario g = *s;
      g.map.grid.nx = g.map.grid.ny = n;
      g.map.has_feasible_point = false;
      MapsSection::Level level{ex, n, {}};
      const std::string path = opt.out + "/" + ex + "_grid" + std::to_string(n) + ".h5";
      if (!WriteMaps(g, filters, path, &level.maps, &error)) {
        std::cerr << error << "\n";
        return SectionOutcome::kFailed;
      }
      std::remove(path.c_str());  // The figures are in the JSON; the 301 map is kept above.
      out->levels.push_back(std::move(level));
    }
    const std::vector<MapSummary>& coarse = out->levels[first].maps;
    const std::vector<MapSummary>& fine = out->levels.back().maps;
    for (std::size_t k = 0; k < coarse.size() && k < fine.size(); ++k) {
      const MapGrowth g{ex + " " + coarse[k].name, coarse[k].type,    coarse[k].lipschitz,
                        fine[k].lipschitz,         coarse[k].spacing, fine[k].spacing};
      // The claim is about steepness: RP's ridge near p1 = 0 (Example 2)
      // against RPRF's bound (Example 3; its RP map is Example 2's).
      if (g.type == FilterType::kRp && ex == "example2") rp = g;
      if (g.type == FilterType::kRprf) rprf = g;
    }
  }
  // (RP's exact singular configuration, where the two active normals become
  // parallel, lies just inside p2's D-disc, so on the safe set RP's figure
  // levels off under refinement instead of growing like 1/spacing.)
  out->claims = MapClaims(rp, rprf);
  return SectionOutcome::kOk;
}

void WriteMapsSection(const ReproduceOptions& opt, const MapsSection& m, std::ostream& md) {
  md << "## Examples 2 and 3: map Lipschitz figure max |dv*|/|dp| (1/s)\n\n"
     << "A jump in v*(p) makes the figure grow like 1/spacing; a Lipschitz map keeps it bounded. "
        "RP's steep ridge runs through the gap next to the origin; its exact singular "
        "configuration "
        "(parallel active normals) lies just inside an obstacle's D-disc, so over the safe set its "
        "figure levels off (near 100 1/s) under further refinement.\n\n"
     << "| scenario | filter | spacing (m) | max dv*/dp | between |\n|---|---|---|---|---|\n";
  for (const MapsSection::Level& level : m.levels) {
    Json json = {{"scenario", level.scenario}, {"filters", Json::array()}};
    for (const MapSummary& x : level.maps) json["filters"].push_back(MapJson(x));
    WriteFile(opt.out + "/" + level.scenario + "_grid" + std::to_string(level.grid) + ".json",
              DumpJson(json) + "\n");
    for (const MapSummary& x : level.maps) {
      md << "| " << level.scenario << " | " << x.name << " | " << Fmt(x.spacing) << " | "
         << Fmt(x.lipschitz) << " | [" << Fmt(x.lipschitz_p[0], 3) << ", "
         << Fmt(x.lipschitz_p[1], 3) << "]-[" << Fmt(x.lipschitz_q[0], 3) << ", "
         << Fmt(x.lipschitz_q[1], 3) << "] |\n";
    }
  }
  md << "\n\n";
}

// ---- Sec. VI-B and VI-C: simulations with every filter of the scenario.
struct SimulationSection {
  std::string name;  ///< "sec6b" or "sec6c".
  Scenario scenario;
  std::vector<RunSummary> runs;
  SimulationFigures figures;
  std::vector<Claim> claims;
  bool completed = true;  ///< Every run completed.
};

SectionOutcome ComputeSimulation(const ReproduceOptions& opt, const std::string& paper,
                                 const std::string& sec, SimulationSection* out) {
  std::optional<Scenario> s = LoadOrReport(paper + sec + ".yaml");
  if (!s) return SectionOutcome::kBadInput;
  out->name = sec;
  out->scenario = *s;
  std::vector<const FilterParams*> filters;
  std::string error;
  SelectFilters(out->scenario, {}, &filters, &error);
  if (!RunScenario(out->scenario, filters, opt.out + "/" + sec + ".h5", nullptr, &out->runs,
                   &error)) {
    std::cerr << error << "\n";
    return SectionOutcome::kFailed;
  }
  for (const RunSummary& r : out->runs) {
    out->completed = out->completed && r.status == RunStatus::kCompleted;
  }
  SimulationFigures& f = out->figures;
  f.D = s->safety.D;
  if (!s->obstacles.empty()) {
    f.gap_centre.assign(s->dimension, 0.0);
    for (const auto& o : s->obstacles) {
      for (int k = 0; k < s->dimension; ++k) f.gap_centre[k] += o.position[k] / s->obstacles.size();
    }
  }
  if (!s->agents.empty()) {
    const auto& v = s->agents[0].command.velocity;
    f.command.assign(v.data(), v.data() + v.size());
  }
  f.rp = RunOfType(filters, out->runs, FilterType::kRp);
  f.rprf = RunOfType(filters, out->runs, FilterType::kRprf);
  out->claims = sec == "sec6b" ? Sec6bClaims(f) : Sec6cClaims(f);
  return SectionOutcome::kOk;
}

void WriteSimulation(const ReproduceOptions& opt, const SimulationSection& sim, std::ostream& md) {
  const Scenario& s = sim.scenario;
  Json json = {{"scenario", sim.name}, {"runs", Json::array()}};
  for (const RunSummary& run : sim.runs) {
    Json& rj = json["runs"].emplace_back();
    rj["name"] = run.run_name;
    AddMetricsJson(run, &rj);
  }
  WriteFile(opt.out + "/" + sim.name + ".json", DumpJson(json) + "\n");
  md << "## "
     << (sim.name == "sec6b" ? "Sec. VI-B: " + Count(s.agents.size(), "quadrotor") + ", " +
                                   Count(s.obstacles.size(), "obstacle")
                             : "Sec. VI-C: " + Count(s.agents.size(), "quadrotor") + " swapping")
     << " (D = " << s.safety.D << ", dt = " << s.simulation.dt
     << " s, dt_control = " << s.simulation.dt_control << " s)\n\n"
     << "| filter | status | min distance (m) | collision | first collision (s) | max dv*/dt "
        "agent 1 (m/s^2) at t (s) | final position agent 1 |\n"
     << "|---|---|---|---|---|---|---|\n";
  for (const RunSummary& r : sim.runs) {
    const int n = s.dimension;
    md << "| " << r.run_name << " | " << ToString(r.status) << " | " << Fmt(r.min_distance) << " | "
       << (r.collision ? "yes" : "no") << " | "
       << (r.collision ? Fmt(r.first_collision_time) : std::string("-")) << " | "
       << Fmt(r.agent_max_vstar_rate[0]) << " at " << Fmt(r.vstar_rate_peak_time[0]) << " | ["
       << Fmt(r.final_position[0], 3) << ", " << Fmt(r.final_position[1 % n], 3) << "] |\n";
  }
  md << "\n";
}

// ---- Sec. VI-B from a grid of start positions (sweeps/sec6b_start_small.yaml), RP vs RPRF.
struct StartSweepSection {
  bool ran = false;
  SweepSpec spec;
  std::vector<SweepCount> counts;
  std::vector<Claim> claims;
};

StartSweepSection ComputeStartSweep(const ReproduceOptions& opt) {
  StartSweepSection out;
  out.ran = RunCountingSweep(opt.scenarios + "/sweeps/sec6b_start_small.yaml",
                             opt.out + "/sec6b_start_small.h5", &out.counts, &out.spec);
  if (!out.ran) out.counts.clear();
  out.claims = StartSweepClaims(out.counts);
  return out;
}

/// "x in [-3, -1], y in [1, 3]": each axis's first and last value, a
/// position's coordinates named x, y, z.
std::string AxesExtent(const SweepSpec& spec) {
  std::string text;
  for (const SweepAxis& a : spec.axes) {
    for (std::size_t p = 0; p < a.paths.size() && a.size() > 0; ++p) {
      const std::string& path = a.paths[p];
      std::string name = path;
      for (const char* c : {"x", "y", "z"}) {
        const std::string tail = std::string("position[") + std::to_string(c[0] - 'x') + "]";
        if (path.size() >= tail.size() &&
            path.compare(path.size() - tail.size(), tail.size(), tail) == 0) {
          name = c;
        }
      }
      text += (text.empty() ? "" : ", ") + name + " in [" + a.values[p].front() + ", " +
              a.values[p].back() + "]";
    }
  }
  return text;
}

void WriteStartSweep(const StartSweepSection& sweep, std::ostream& md) {
  if (!sweep.ran) return;
  md << "## Sec. VI-B from " << sweep.spec.NumPoints() << " start positions ("
     << AxesExtent(sweep.spec) << ")\n\n";
  WriteCounts(sweep.counts, md);
}

#ifdef SAFEQP_WITH_IDENT
std::string Fixed(double v, int decimals) {
  if (!std::isfinite(v)) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

// ---- Sec. VI-A: the actuation model identified from the paper's flight log
// (fit on the RP phase, validated on the RPRF phase) with both structures,
// beside the paper's model, and the start sweep flown with each.
// The two configs of Sec. VI-A, in the identification folder's data/.
constexpr const char* kIdentificationConfigs[2] = {"crazyflie_real.yaml",
                                                   "crazyflie_real_diagonal.yaml"};

struct IdentificationSection {
  struct Model {
    std::string label, stem;  ///< "identified, coupled"; DIR/STEM.{yaml,h5,json}.
    std::string config;       ///< The config's file name (in opt.identification/data).
    bool identified = false;  ///< report is filled and STEM.{yaml,h5,json} written.
    bool flown = false;       ///< The start sweep ran (sweep_spec, safety, sweep).
    std::string why;          ///< What failed.
    bool bad_input = false;   ///< The config or its log did not load (exit 2 at the end).
    ident::IdentifyReport report;
    SweepSpec sweep_spec;
    BarrierParams safety;  ///< The sweep's base scenario's safety.
    std::vector<SweepCount> sweep;
  };
  std::vector<Model> models;
  std::vector<Claim> claims;
  bool completed = true;  ///< Every identification and sweep ran.
  /// Some config or flight log did not load: bad input.
  bool BadInput() const {
    for (const Model& m : models) {
      if (m.bad_input) return true;
    }
    return false;
  }
  /// Stems of the identified models' files.
  std::vector<std::string> Stems() const {
    std::vector<std::string> out;
    for (const Model& m : models) {
      if (m.identified) out.push_back(m.stem);
    }
    return out;
  }
};

/// Identifies the model of `config_path` and writes DIR/STEM.{yaml,h5,json}.
bool IdentifyModel(const ReproduceOptions& opt, const std::string& config_path,
                   IdentificationSection::Model* m) {
  ident::IdentConfig config;
  std::vector<LoadMessage> errors, warnings;
  const bool ok =
      ident::ReadIdentConfig(config_path, &config, &errors, &warnings) &&
      ident::Identify(config, &m->report, &errors) == ident::IdentifyOutcome::kIdentified;
  for (const LoadMessage& w : warnings) std::cerr << w.ToString() << "\n";
  for (const LoadMessage& w : m->report.warnings) std::cerr << w.ToString() << "\n";
  if (!ok) {
    for (const LoadMessage& e : errors) std::cerr << e.ToString() << "\n";
    m->why = config_path + ": bad input (see above)";
    m->bad_input = true;
    return false;
  }
  const std::string path = opt.out + "/" + m->stem;
  if (!ident::WriteIdentifiedModel(path + ".yaml", m->report, &m->why) ||
      !ident::WriteIdentifyH5(path + ".h5", m->report, &m->why)) {
    return false;
  }
  if (!WriteFile(path + ".json", ident::IdentifyJson(m->report) + "\n")) {
    m->why = path + ".json: cannot write";
    return false;
  }
  return true;
}

/// The start-position sweep of the paper's model with the identified one
/// (DIR/STEM.yaml) in its place: DIR/STEM_sec6b_start.{sweep.yaml,h5}.
bool FlyModel(const ReproduceOptions& opt, IdentificationSection::Model* m) {
  const std::string model = opt.out + "/" + m->stem + ".yaml";
  char resolved[PATH_MAX];
  const std::string model_path = ::realpath(model.c_str(), resolved) ? resolved : model;
  const std::string sweep_path = opt.out + "/" + m->stem + "_sec6b_start.sweep.yaml";
  std::string sweep_text;
  if (!SweepWithAxis(opt.scenarios + "/sweeps/sec6b_start_small.yaml", "agents[0].actuation.model",
                     DumpJson(Json(model_path)), &sweep_text, &m->why)) {
    return false;
  }
  if (!WriteFile(sweep_path, sweep_text)) {
    m->why = sweep_path + ": cannot write";
    return false;
  }
  if (!RunCountingSweep(sweep_path, opt.out + "/" + m->stem + "_sec6b_start.h5", &m->sweep,
                        &m->sweep_spec, &m->safety)) {
    m->why = sweep_path + ": the sweep failed (see above)";
    return false;
  }
  return true;
}

/// The claims' view of a model.
ident::ModelFigures FiguresOf(const std::string& name, const ident::Evaluation& eval, bool verified,
                              const ident::VerifyReport& verify) {
  return {name, ident::ValidationOf(eval), verified, verify};
}

IdentificationSection ComputeIdentification(const ReproduceOptions& opt) {
  IdentificationSection out;
  out.models.resize(2);
  out.models[0].label = "identified, coupled";
  out.models[0].stem = "crazyflie_identified";
  out.models[0].config = kIdentificationConfigs[0];
  out.models[1].label = "identified, per axis";
  out.models[1].stem = "crazyflie_identified_diagonal";
  out.models[1].config = kIdentificationConfigs[1];
  std::vector<ident::IdentifiedModelFigures> figures;
  for (IdentificationSection::Model& m : out.models) {
    m.identified = IdentifyModel(opt, opt.identification + "/data/" + m.config, &m);
    m.flown = m.identified && FlyModel(opt, &m);
    if (!m.flown) {
      std::cerr << "reproduce: " << m.why << "\n";
      out.completed = false;
    }
    ident::IdentifiedModelFigures f;
    f.label = m.label;
    f.config = m.config;
    if (m.identified) {
      const ident::OrderResult& best = m.report.best();
      f.model = FiguresOf(m.stem, best.eval, m.report.verified, m.report.verify);
      if (!m.report.compared.empty()) {
        const ident::Comparison& c = m.report.compared[0];
        f.compared = FiguresOf(c.name, c.eval, true, c.verify);
      }
    } else {
      f.why = m.why;
    }
    figures.push_back(std::move(f));
  }
  out.claims = ident::IdentificationClaims(figures);
  return out;
}

/// "state 55" for the filter "state == 55", else the filter as written.
std::string PhaseText(const ident::RowFilter& f) {
  using Op = ident::RowFilter::Cond::Op;
  if (f.any_of.size() == 1 && f.any_of[0].size() == 1 && f.any_of[0][0].op == Op::kEq) {
    return f.any_of[0][0].column + " " + Fmt(f.any_of[0][0].value);
  }
  return "`" + f.text + "`";
}

void WriteIdentification(const ReproduceOptions& opt, const IdentificationSection& sec,
                         std::ostream& md) {
  const IdentificationSection::Model* first = nullptr;  // The first identified model.
  const IdentificationSection::Model* flown = nullptr;  // The first flown.
  for (const IdentificationSection::Model& m : sec.models) {
    if (m.identified && first == nullptr) first = &m;
    if (m.flown && flown == nullptr) flown = &m;
  }
  md << "## Sec. VI-A: the actuation model, identified from the paper's flight log\n\n";
  if (first == nullptr) {
    md << "Not run: the identification failed (see the errors on stderr).\n\n";
    return;
  }
  const ident::Dataset& data = first->report.data;
  const ident::SplitConfig& split = first->report.config.split;
  const ident::Comparison* paper_model =
      first->report.compared.empty() ? nullptr : &first->report.compared[0];
  // The configs compare with scenarios/models/crazyflie.yaml, the paper's model.
  const std::string paper_label = paper_model != nullptr && paper_model->name == "crazyflie"
                                      ? "paper's model (SPEC section 4)"
                                  : paper_model != nullptr ? "compared: " + paper_model->name
                                                           : "";
  const int records = static_cast<int>(data.record_keys.size());
  md << "Configs `" << opt.identification << "/data/{";
  for (std::size_t k = 0; k < sec.models.size(); ++k) {
    md << (k ? ", " : "") << sec.models[k].config;
  }
  md << "}`: input v* (`ures`), output the measured positions (the model includes the integrator), "
        "one model for the "
     << CountWord(records)
     << " Crazyflies, Assumption 1 imposed (C A^-1 B = -I), order by BIC. "
        "Estimation on the RP phase ("
     << (split.by == ident::SplitConfig::By::kFilter ? PhaseText(split.estimation) : "-")
     << "), validation on the RPRF phase ("
     << (split.by == ident::SplitConfig::By::kFilter ? PhaseText(split.validation) : "-")
     << "). Fit % of the step-mean velocity (x / y); initial states by least squares for every "
        "model.\n\n"
     << "| model | states | set | all agents |";
  for (int r = 0; r < records; ++r) md << " " << data.RecordName(r) << " |";
  md << "\n|---|---|---|---|";
  for (int r = 0; r < records; ++r) md << "---|";
  md << "\n";
  for (int set = 0; set < 2; ++set) {
    auto row = [&](const std::string& name, int states, const ident::Evaluation& e) {
      md << "| " << name << " | " << states << " | " << (set == 0 ? "estimation" : "**validation**")
         << " | " << ident::FitText(e.set[set]) << " |";
      for (int r = 0; r < records; ++r) {
        auto it = e.record[set].find(r);
        md << " " << (it == e.record[set].end() ? std::string("-") : ident::FitText(it->second))
           << " |";
      }
      md << "\n";
    };
    for (const IdentificationSection::Model& m : sec.models) {
      if (!m.identified) continue;
      row(m.label, static_cast<int>(m.report.best().fit.A.rows()), m.report.best().eval);
    }
    if (paper_model != nullptr)
      row(paper_label, static_cast<int>(paper_model->A.rows()), paper_model->eval);
  }
  md << "\nVerification (`safeqp verify`) and Sec. VI-B flown with each model from the "
     << (flown != nullptr ? std::to_string(flown->sweep_spec.NumPoints()) : std::string("-"))
     << " start positions of the sweep above (`*_sec6b_start.h5`):\n\n"
     << "| model | time (s) | max Re(lambda) (1/s) | \\|I + C A^-1 B\\| | Assumption 1 | "
        "peak-to-peak gain (s) | "
        "H-inf (s) | Lyapunov IOS gain (s) | RP collisions | RPRF collisions | RPRF smallest min "
        "distance (m) |\n"
     << "|---|---|---|---|---|---|---|---|---|---|---|\n";
  auto verify_row = [&](const std::string& name, const std::string& seconds,
                        const ident::VerifyReport& v, const std::vector<SweepCount>& sweep) {
    md << "| " << name << " | " << seconds << " | " << Fmt(v.stability_margin, 3) << " | "
       << Fmt(v.dc_residual, 3) << " | " << (v.passes() ? "holds" : "fails") << " | "
       << Fmt(v.peak_to_peak.value, 4) << " | " << Fmt(v.hinf.value, 4) << " | "
       << Fmt(v.headline().gain, 4) << (v.paper.valid ? " (P = I)" : " (Lyapunov-equation P)")
       << " |";
    std::string rp = "-", rprf = "-", worst = "-";
    for (const SweepCount& c : sweep) {
      const std::string n = std::to_string(c.collisions) + " of " + std::to_string(c.runs);
      if (c.type == FilterType::kRp) rp = n;
      if (c.type == FilterType::kRprf) rprf = n, worst = Fmt(c.worst);
    }
    md << " " << rp << " | " << rprf << " | " << worst << " |\n";
  };
  for (const IdentificationSection::Model& m : sec.models) {
    if (!m.identified) continue;
    verify_row(m.label, Fmt(m.report.seconds_total, 3), m.report.verify, m.sweep);
  }
  if (paper_model != nullptr) {
    std::vector<SweepCount> none;
    verify_row("paper's model", "-", paper_model->verify, none);
  }
  md << "\nThe paper's margins (D_s - D = "
     << (flown != nullptr ? Fmt(flown->safety.D_s - flown->safety.D) : std::string("-"))
     << " m, alpha_V) were chosen for its model. Where an identified "
        "model's tracking is slower (a larger peak-to-peak gain from dv*/dt to v - v*), the same "
        "margins "
        "need not keep RPRF safe: the collision counts above are measurements, not claims of the "
        "paper.\n\n";
}

// ---- Sec. VI-C's real flight replayed against the simulation with the
// paper's model and each identified one (a measurement: the paper makes no
// claim about it). Writes DIR/sec6c_flight_replay.{h5,json}.
struct ReplaySection {
  std::string path;  ///< The replay config.
  bool ran = false;  ///< Replayed and its files written.
  ident::ReplayConfig config;
  std::vector<ident::PhaseLog> logs;
  std::vector<ident::PhaseReplay> phases;  ///< Point into `logs`: the section stays in place.
  ReplaySection() = default;
  ReplaySection(const ReplaySection&) = delete;
  ReplaySection& operator=(const ReplaySection&) = delete;
};

void ComputeReplay(const ReproduceOptions& opt, const std::vector<std::string>& identified,
                   ReplaySection* out) {
  out->path = opt.scenarios + "/replay/sec6c_flight.yaml";
  std::vector<LoadMessage> errors, warnings;
  bool ok = ident::ReadReplayConfig(out->path, &out->config, &errors);
  for (const std::string& stem : identified) {
    std::string why;
    ok = ok &&
         ident::AddReplayModel(stem + "=" + opt.out + "/" + stem + ".yaml", &out->config, &why);
  }
  std::vector<ident::ReplayModel> models;
  ok = ok && ident::BuildReplayModels(out->config, &models, &errors) &&
       ident::ReadReplayLog(out->config, &out->logs, &errors, &warnings);
  if (!ok) {
    for (const LoadMessage& e : errors) std::cerr << e.ToString() << "\n";
    return;
  }
  for (const ident::PhaseLog& log : out->logs) {
    out->phases.push_back(ident::ReplayPhase(out->config, log, models));
  }
  std::string why;
  if (!ident::WriteReplayH5(opt.out + "/sec6c_flight_replay.h5", out->config, out->phases, &why) ||
      !WriteFile(opt.out + "/sec6c_flight_replay.json",
                 ident::ReplayJson(out->config, out->phases) + "\n")) {
    std::cerr << "reproduce: " << (why.empty() ? "sec6c_flight_replay.json: cannot write" : why)
              << "\n";
    return;
  }
  out->ran = true;
}

void WriteReplay(const ReplaySection& rep, std::ostream& md) {
  if (!rep.ran) {
    // Files not written after a complete replay are reported on stderr only.
    if (rep.phases.empty()) {
      md << "## Sec. VI-C: the real flight replayed\n\nNot run: " << rep.path
         << " (see the errors on stderr).\n\n";
    }
    return;
  }
  md << "## Sec. VI-C: the real flight replayed (a measurement, not a claim of the paper)\n\n"
     << "`safeqp replay " << rep.path
     << "`: each agent starts at its measured position at the start of each "
        "segment and is flown by the logged references through the onboard controller, the phase's "
        "filter "
        "and a model; the open loop feeds the logged v* to the model; the filter check recomputes "
        "v* from "
        "the logged positions and commands. Filter parameters from the log (D_s, alpha_V), and the "
        "pair of "
        "the search grid closest to the onboard filter.\n\n"
     << "| phase | model | closed loop rms / max (m) | min distance sim / measured (m) | closed "
        "loop, best "
        "(D_s, alpha_V): rms / max (m) | open-loop fit % x / y | filter check rms (m/s), within "
        "tolerance | "
        "best (D_s, alpha_V): rms (m/s), within |\n|---|---|---|---|---|---|---|---|\n";
  for (const ident::PhaseReplay& ph : rep.phases) {
    for (const ident::ModelReplay& m : ph.models) {
      md << "| " << ph.log->spec.name << " | " << m.name << " | " << Fixed(m.closed.rms, 3) << " / "
         << Fixed(m.closed.max, 3) << " | " << Fixed(m.closed.min_distance.value, 3) << " / "
         << Fixed(ph.min_distance_measured.value, 3) << " | "
         << (m.has_matched ? Fixed(m.matched.rms, 3) + " / " + Fixed(m.matched.max, 3)
                           : std::string("-"))
         << " | " << Fixed(m.open.fit[0], 1) << " / " << Fixed(m.open.fit[1], 1) << " | "
         << Fmt(ph.check.rms, 3) << ", " << Fixed(100 * ph.check.agree_fraction, 1) << " % | ";
      if (ph.search.rms.empty()) {
        md << "- |\n";
      } else {
        md << "(" << Fmt(ph.search.best_D_s) << ", " << Fmt(ph.search.best_alpha_V)
           << "): " << Fmt(ph.search.best_rms, 3) << ", "
           << Fixed(100 * ph.search.best_agree_fraction, 1) << " % |\n";
      }
    }
  }
  md << "\n";
}
#endif

/// `text` as a markdown table cell: '|' escaped.
std::string Cell(const std::string& text) {
  std::string out;
  for (const char c : text) out += c == '|' ? std::string("\\|") : std::string(1, c);
  return out;
}

void WriteClaims(const std::vector<Claim>& claims, std::ostream& md) {
  md << "## Claims\n\n| claim | evidence | holds |\n|---|---|---|\n";
  for (const Claim& c : claims) {
    md << "| " << Cell(c.what) << " | " << Cell(c.evidence) << " | "
       << (c.holds()                             ? "yes"
           : c.verdict == ClaimVerdict::kMissing ? "**NO** (missing)"
                                                 : "**NO**")
       << " |\n";
  }
  md << "\n";
}

/// Draws the figures with the plotting tools; false when one failed.
bool DrawFigures(const ReproduceOptions& opt, const std::vector<std::string>& identified,
                 bool replayed, std::ostream& md) {
  bool ok = true;
  const std::string py = "/usr/bin/python3";
  auto quote = [](const std::string& x) {  // Single-quoted for the shell.
    std::string q = "'";
    for (const char c : x) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return q + "'";
  };
  auto run = [&](const std::string& script, const std::string& file,
                 const std::string& extra = "") {
    const std::string cmd = py + " " + quote(opt.tools + "/" + script) + " " +
                            quote(opt.out + "/" + file) + extra + " > /dev/null";
    if (std::system(cmd.c_str()) != 0) {
      std::cerr << "reproduce: plotting failed: " << cmd << "\n";
      ok = false;
    }
  };
  run("plot_map.py", "example2.h5");
  run("plot_map.py", "example3.h5");
  // The numbers each figure draws: STEM_figures.json (the tools' --json).
  auto json_to = [&](const std::string& stem) {
    return " --json " + quote(opt.out + "/" + stem + "_figures.json");
  };
  run("plot_trace.py", "sec6b.h5", json_to("sec6b"));
  run("plot_trace.py", "sec6c.h5", json_to("sec6c"));
  run("plot_sweep.py", "sec6b_start_small.h5", json_to("sec6b_start_small"));
  if (replayed) run("plot_replay.py", "sec6c_flight_replay.h5");
  // Animations (small GIFs): Sec. VI-B to t = 6 s (RP collides at 4.3 s), Sec. VI-C whole.
  run("animate_trace.py", "sec6b.h5",
      " -o " + quote(opt.out + "/sec6b.gif") + " --tmax 6 --max-frames 90");
  run("animate_trace.py", "sec6c.h5", " -o " + quote(opt.out + "/sec6c.gif") + " --max-frames 100");
  for (const std::string& stem : identified) {
    run("plot_identification.py", stem + ".h5");
    run("plot_sweep.py", stem + "_sec6b_start.h5", json_to(stem + "_sec6b_start"));
  }
  md << "Figures: example2_rp.png (Example 2), example3_rprf.png and example3_feasible_sets.png "
        "(Example 3), sec6b_trajectories.png, sec6b_vstar.png, sec6b_min_distance.png "
        "(Sec. VI-B), sec6c_trajectories.png, sec6c_vstar.png, sec6c_min_distance.png (Sec. "
        "VI-C), "
        "sec6b_start_small_heatmap_{rp,rprf,rp_minus_rprf}.png (start-position sweep)";
  for (const std::string& stem : identified) {
    md << ", " << stem << "_signals.png and " << stem << "_orders.png (Sec. VI-A), " << stem
       << "_sec6b_start_heatmap_{rp,rprf,rp_minus_rprf}.png";
  }
  if (replayed)
    md << ", sec6c_flight_replay_{rp,rprf}_{trajectories,vstar,error}.png (Sec. VI-C flight "
          "replayed)";
  md << "; animations sec6b.gif and sec6c.gif (RP and RPRF side by side). The numbers each "
        "figure draws are in *_figures.json.\n";
  return ok;
}

int ExitCode(SectionOutcome o) {
  return o == SectionOutcome::kBadInput ? kExitBadInput : kExitRunFailed;
}

// The input files reproduce reads, checked before any work (and before the
// output folder is made): a wrong --scenarios or --identification is bad
// input (exit 2), not a failure found minutes later.
bool InputsPresent(const ReproduceOptions& opt) {
  struct Need {
    const char* flag;
    const std::string& dir;
    std::string file;
    const char* holds;
  };
  const char* scenario_folder = "paper/, sweeps/ and replay/ as the repository's scenarios/ does";
  std::vector<Need> needs;
  for (const char* f :
       {"paper/example1.yaml", "paper/example2.yaml", "paper/example3.yaml", "paper/sec6b.yaml",
        "paper/sec6c.yaml", "sweeps/sec6b_start_small.yaml", "replay/sec6c_flight.yaml"}) {
    needs.push_back({"--scenarios", opt.scenarios, f, scenario_folder});
  }
#ifdef SAFEQP_WITH_IDENT
  for (const char* f : kIdentificationConfigs) {
    needs.push_back({"--identification", opt.identification, std::string("data/") + f,
                     "data/crazyflie_real.yaml, data/crazyflie_real_diagonal.yaml and the flight "
                     "log they name, as the repository's identification/ does"});
  }
#endif
  for (const Need& n : needs) {
    const std::string path = n.dir + "/" + n.file;
    struct stat st;
    if (::stat(path.c_str(), &st) != 0 || !S_ISREG(st.st_mode) || ::access(path.c_str(), R_OK)) {
      std::cerr << "reproduce: " << n.flag << " " << n.dir << ": " << path
                << " does not exist or cannot be read (the folder must hold " << n.holds << ")\n";
      return false;
    }
  }
  return true;
}

int RunReproduce(const ReproduceOptions& opt) {
  if (!InputsPresent(opt)) return kExitBadInput;
  if (::mkdir(opt.out.c_str(), 0777) != 0 && errno != EEXIST) {
    std::cerr << opt.out << ": cannot create the output directory\n";
    return kExitRunFailed;
  }
  const std::string paper = opt.scenarios + "/paper/";
  std::vector<SectionClaims> sections;  // Every claim, by section (DIR/claims.json).
  auto add = [&sections](const std::string& section, const std::vector<Claim>& claims) {
    sections.push_back({section, claims});
  };
  std::ostringstream md;
  md << "# safeqp " << kVersion << ": the paper's results\n\n"
     << "Produced by `safeqp reproduce -o " << opt.out << "` from `" << paper << "`.\n\n";

  // Each section computes its figures and claims, then writes its part of the
  // summary and its JSON files.
  Example1Section ex1;
  if (const SectionOutcome o = ComputeExample1(paper, &ex1); o != SectionOutcome::kOk) {
    return ExitCode(o);
  }
  WriteExample1(opt, ex1, md);
  add("Example 1", ex1.claims);

  MapsSection maps;
  if (const SectionOutcome o = ComputeMaps(opt, paper, &maps); o != SectionOutcome::kOk) {
    return ExitCode(o);
  }
  WriteMapsSection(opt, maps, md);
  add("Examples 2 and 3", maps.claims);

  bool ok = true;  // Every run completed and every step ran (claims apart).
  for (const std::string sec : {"sec6b", "sec6c"}) {
    SimulationSection sim;
    if (const SectionOutcome o = ComputeSimulation(opt, paper, sec, &sim);
        o != SectionOutcome::kOk) {
      return ExitCode(o);
    }
    WriteSimulation(opt, sim, md);
    add(sec == "sec6b" ? "Sec. VI-B" : "Sec. VI-C", sim.claims);
    ok = ok && sim.completed;
  }

  const StartSweepSection sweep = ComputeStartSweep(opt);
  WriteStartSweep(sweep, md);
  add("Sec. VI-B sweep", sweep.claims);

#ifdef SAFEQP_WITH_IDENT
  const IdentificationSection identification = ComputeIdentification(opt);
  WriteIdentification(opt, identification, md);
  add("Sec. VI-A", identification.claims);
  ok = ok && identification.completed;
  const bool bad_input = identification.BadInput();
  const std::vector<std::string> identified = identification.Stems();
  ReplaySection replay;
  ComputeReplay(opt, identified, &replay);
  WriteReplay(replay, md);
  const bool replayed = replay.ran;
  if (!replayed) ok = false;
#else
  const std::vector<std::string> identified;
  const bool bad_input = false;
  const bool replayed = false;
  md << "## Sec. VI-A: identification\n\nNot run: this safeqp was built without the identification "
        "module (-DSAFEQP_BUILD_IDENT=OFF).\n\n";
#endif

  std::vector<Claim> claims;
  for (const SectionClaims& s : sections)
    claims.insert(claims.end(), s.claims.begin(), s.claims.end());
  if (!WriteFile(opt.out + "/claims.json", ClaimsJson(sections) + "\n")) {
    std::cerr << opt.out << "/claims.json: cannot write\n";
    ok = false;
  }
  WriteClaims(claims, md);
  if (opt.plots && !DrawFigures(opt, identified, replayed, md)) ok = false;
  WriteFile(opt.out + "/summary.md", md.str());
  std::cout << md.str();
  // Everything that could run is written; a config that did not load is bad input.
  if (bad_input) return kExitBadInput;
  return ok && AllHold(claims) ? kExitOk : kExitRunFailed;
}

}  // namespace

void AddReproduceCommand(CLI::App& app, int* exit_code) {
  auto opt = std::make_shared<ReproduceOptions>();
  CLI::App* cmd = app.add_subcommand(
      "reproduce", "Reproduce the paper's Examples 1-3 and Sec. VI-B/VI-C into a folder");
  cmd->add_option("-o,--output", opt->out, "Output folder (created if missing)")->required();
  cmd->add_option("--scenarios", opt->scenarios, "Scenario folder (holds paper/)")
      ->capture_default_str();
  cmd->add_option("--tools", opt->tools, "Folder of the plotting scripts")->capture_default_str();
  cmd->add_option("--identification", opt->identification,
                  "Identification folder (holds data/crazyflie_real.yaml and the flight log)")
      ->capture_default_str();
  cmd->add_flag("!--no-plots", opt->plots, "Skip the PNG figures");
  cmd->callback([opt, exit_code]() { *exit_code = RunReproduce(*opt); });
}

}  // namespace safeqp::app
