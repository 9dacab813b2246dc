// safeqp reproduce -o DIR [--scenarios DIR] [--tools DIR] [--no-plots]
//
// Reproduces the paper's results (SPEC section 5) into DIR:
//   example1.txt/.json       Example 1: the conventional QP is infeasible, with the conflict
//   example{2,3}.h5          maps (grid of the scenario) and example{2,3}_grid{N}.json for
//                            N = 151, 301, 601 (the Lipschitz figure against grid spacing)
//   sec6b.h5, sec6c.h5       traces of Sec. VI-B and VI-C with RP and RPRF (+ .json metrics)
//   *.png                    figures, drawn by tools/plot_map.py and tools/plot_trace.py
//   summary.md               the table of numbers behind each claim, with a verdict
// Exit code 0 when everything ran and every claim holds, 1 otherwise.
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <sys/stat.h>

#include "actions.h"
#include "commands.h"
#include "common.h"
#include "core/version.h"
#include "io/results_table.h"
#include "io/scenario_loader.h"
#include "sweep_command.h"

#ifndef SAFEQP_DEFAULT_SOURCE_DIR
#define SAFEQP_DEFAULT_SOURCE_DIR "."
#endif

namespace safeqp::app {

namespace {

struct ReproduceOptions {
  std::string out;
  std::string scenarios = std::string(SAFEQP_DEFAULT_SOURCE_DIR) + "/scenarios";
  std::string tools = std::string(SAFEQP_DEFAULT_SOURCE_DIR) + "/tools";
  bool plots = true;
};

std::string Fmt(double v, int prec = 4) {
  std::ostringstream os;
  os.precision(prec);
  os << v;
  return os.str();
}

bool WriteFile(const std::string& path, const std::string& text) {
  std::ofstream f(path);
  f << text;
  return static_cast<bool>(f);
}

const RunSummary* Find(const std::vector<RunSummary>& runs, const std::string& name) {
  for (const RunSummary& r : runs) {
    if (r.run_name == name) return &r;
  }
  return nullptr;
}

int RunReproduce(const ReproduceOptions& opt) {
  if (::mkdir(opt.out.c_str(), 0777) != 0 && errno != EEXIST) {
    std::cerr << opt.out << ": cannot create the output directory\n";
    return kExitRunFailed;
  }
  const std::string paper = opt.scenarios + "/paper/";
  auto load = [&](const std::string& name) -> std::optional<Scenario> {
    return LoadOrReport(paper + name);
  };
  bool ok = true;
  std::vector<std::string> claims;  // "| claim | evidence | holds |"
  auto claim = [&](const std::string& what, const std::string& evidence, bool holds) {
    claims.push_back("| " + what + " | " + evidence + " | " + (holds ? "yes" : "**NO**") + " |");
    ok = ok && holds;
  };
  std::ostringstream md;
  md << "# safeqp " << kVersion << ": the paper's results\n\n"
     << "Produced by `safeqp reproduce -o " << opt.out << "` from `" << paper << "`.\n\n";

  // Example 1.
  std::optional<Scenario> ex1 = load("example1.yaml");
  if (!ex1) return kExitBadInput;
  {
    const Scenario& s = *ex1;
    std::unique_ptr<SafetyFilter> f = SafetyFilter::Create(s.filters[0], s.dimension);
    const std::vector<double> nb = s.NeighborsOf(0);
    const std::vector<std::string> names = NeighborNames(s, 0);
    FilterWorkspace ws(static_cast<int>(names.size()), 0);
    FilterState st;
    FilterResult r;
    f->Evaluate(s.agents[0].position.data(), nb.data(), static_cast<int>(names.size()),
                s.agents[0].command.velocity.data(), &st, &ws, &r);
    std::string conflict;
    for (int k = 0; k < r.conflict.size; ++k) {
      conflict += (k ? ", " : "") + RowName(*f, names, r.conflict.index[k]);
    }
    md << "## Example 1: conventional QP with the margin extended to D_s = 1\n\n"
       << "At p1 = 0 the QP is **" << ToString(r.status) << "**; conflicting constraints: "
       << (conflict.empty() ? "none" : conflict) << ".\n\n";
    WriteFile(opt.out + "/example1.txt", std::string("status: ") + ToString(r.status) +
                                             "\nconflicting constraints: " + conflict + "\n");
    WriteFile(opt.out + "/example1.json", "{\"status\":" + JsonString(ToString(r.status)) +
                                              ",\"conflict\":" + JsonString(conflict) + "}\n");
    claim("Example 1: conventional QP infeasible at p1 = 0", std::string("status ") + ToString(r.status),
          r.status == FilterStatus::kInfeasible && r.conflict.size == 2);
  }

  // Examples 2 and 3: maps and the Lipschitz figure against grid spacing.
  md << "## Examples 2 and 3: map Lipschitz figure max |dv*|/|dp| (1/s)\n\n"
     << "A jump in v*(p) makes the figure grow like 1/spacing; a Lipschitz map keeps it bounded. "
        "RP's steep ridge runs through the gap next to the origin; its exact singular configuration "
        "(parallel active normals) lies just inside an obstacle's D-disc, so over the safe set its "
        "figure levels off (near 100 1/s) under further refinement.\n\n"
     << "| scenario | filter | spacing (m) | max dv*/dp | between |\n|---|---|---|---|---|\n";
  struct Growth {
    std::string filter;
    double coarse = 0, fine = 0;
  };
  std::vector<Growth> growth;
  for (const std::string ex : {"example2", "example3"}) {
    std::optional<Scenario> s = load(ex + ".yaml");
    if (!s) return kExitBadInput;
    std::vector<const FilterParams*> filters;
    std::string error;
    SelectFilters(*s, {}, &filters, &error);
    std::vector<MapSummary> maps;
    if (!WriteMaps(*s, filters, opt.out + "/" + ex + ".h5", &maps, &error)) {
      std::cerr << error << "\n";
      return kExitRunFailed;
    }
    std::vector<std::vector<MapSummary>> levels;
    for (const int n : {151, 301, 601}) {
      Scenario g = *s;
      g.map.grid.nx = g.map.grid.ny = n;
      g.map.has_feasible_point = false;
      std::vector<MapSummary> m;
      const std::string path = opt.out + "/" + ex + "_grid" + std::to_string(n) + ".h5";
      if (!WriteMaps(g, filters, path, &m, &error)) {
        std::cerr << error << "\n";
        return kExitRunFailed;
      }
      std::remove(path.c_str());  // The figures are in the JSON; the 301 map is kept above.
      std::string json = "{\"scenario\":" + JsonString(ex) + ",\"filters\":[";
      for (size_t k = 0; k < m.size(); ++k) json += (k ? "," : "") + MapJson(m[k]);
      WriteFile(opt.out + "/" + ex + "_grid" + std::to_string(n) + ".json", json + "]}\n");
      for (const MapSummary& x : m) {
        md << "| " << ex << " | " << x.name << " | " << Fmt(x.spacing) << " | " << Fmt(x.lipschitz)
           << " | [" << Fmt(x.lipschitz_p[0], 3) << ", " << Fmt(x.lipschitz_p[1], 3) << "]-["
           << Fmt(x.lipschitz_q[0], 3) << ", " << Fmt(x.lipschitz_q[1], 3) << "] |\n";
      }
      levels.push_back(m);
    }
    for (size_t k = 0; k < levels[0].size(); ++k) {
      if (ex == "example3" && levels[0][k].type == FilterType::kRp) continue;  // Same as Example 2.
      growth.push_back({ex + " " + levels[0][k].name, levels[0][k].lipschitz, levels[2][k].lipschitz});
    }
  }
  md << "\n";
  // The claim is about steepness: RP's ridge near p1 = 0 against RPRF's bound.
  // (RP's exact singular configuration, where the two active normals become
  // parallel, lies just inside p2's D-disc, so on the safe set RP's figure
  // levels off under refinement instead of growing like 1/spacing.)
  const Growth* rp_map = nullptr;
  const Growth* rprf_map = nullptr;
  for (const Growth& g : growth) {
    (g.filter.find("rprf") == std::string::npos ? rp_map : rprf_map) = &g;
  }
  if (rp_map != nullptr && rprf_map != nullptr) {
    claim("Example 2: RP's map changes suddenly near p1 = 0 (Lipschitz figure far above RPRF's)",
          "finest grid: RP " + Fmt(rp_map->fine) + " vs RPRF " + Fmt(rprf_map->fine) + " 1/s (x" +
              Fmt(rp_map->fine / rprf_map->fine, 3) + ")",
          rp_map->fine > 5.0 * rprf_map->fine);
    claim("Example 3: RPRF's map is Lipschitz (figure bounded under refinement)",
          "RPRF " + Fmt(rprf_map->coarse) + " -> " + Fmt(rprf_map->fine) +
              " 1/s for 4x finer spacing; RP " + Fmt(rp_map->coarse) + " -> " + Fmt(rp_map->fine),
          rprf_map->fine < 1.5 * rprf_map->coarse);
  }
  md << "\n";

  // Sec. VI-B and VI-C: simulations.
  for (const std::string sec : {"sec6b", "sec6c"}) {
    std::optional<Scenario> s = load(sec + ".yaml");
    if (!s) return kExitBadInput;
    std::vector<const FilterParams*> filters;
    std::string error;
    SelectFilters(*s, {}, &filters, &error);
    std::vector<RunSummary> runs;
    if (!RunScenario(*s, filters, opt.out + "/" + sec + ".h5", nullptr, &runs, &error)) {
      std::cerr << error << "\n";
      return kExitRunFailed;
    }
    std::string json = "{\"scenario\":" + JsonString(sec) + ",\"runs\":[";
    for (size_t k = 0; k < runs.size(); ++k) {
      json += std::string(k ? "," : "") + "{\"name\":" + JsonString(runs[k].run_name) + "," +
              MetricsJson(runs[k]) + "}";
    }
    WriteFile(opt.out + "/" + sec + ".json", json + "]}\n");
    md << "## " << (sec == "sec6b" ? "Sec. VI-B: one quadrotor, two obstacles" : "Sec. VI-C: three quadrotors swapping")
       << " (D = " << s->safety.D << ", dt = " << s->simulation.dt << " s, dt_control = "
       << s->simulation.dt_control << " s)\n\n"
       << "| filter | status | min distance (m) | collision | first collision (s) | max dv*/dt agent 1 (m/s^2) at t (s) | final position agent 1 |\n"
       << "|---|---|---|---|---|---|---|\n";
    for (const RunSummary& r : runs) {
      const int n = s->dimension;
      md << "| " << r.run_name << " | " << r.status << " | " << Fmt(r.min_distance) << " | "
         << (r.collision ? "yes" : "no") << " | "
         << (r.collision ? Fmt(r.first_collision_time) : std::string("-")) << " | "
         << Fmt(r.agent_max_vstar_rate[0]) << " at " << Fmt(r.vstar_rate_peak_time[0]) << " | ["
         << Fmt(r.final_position[0], 3) << ", " << Fmt(r.final_position[1 % n], 3) << "] |\n";
      ok = ok && r.status == "completed";
    }
    md << "\n";
    const RunSummary* rp = Find(runs, "rp");
    const RunSummary* rprf = Find(runs, "rprf");
    if (rp == nullptr || rprf == nullptr) {
      claim(sec + ": runs named rp and rprf exist", "missing", false);
      continue;
    }
    if (sec == "sec6b") {
      claim("Sec. VI-B: RP collides", "min distance " + Fmt(rp->min_distance) + " < D = 0.6",
            rp->collision);
      claim("Sec. VI-B: RPRF does not collide", "min distance " + Fmt(rprf->min_distance) + " >= 0.6",
            !rprf->collision);
      // Past the gap: the final position lies beyond the obstacles along v^c = [2, -2].
      const double along = (rprf->final_position[0] - rprf->final_position[1]) / std::sqrt(2.0);
      claim("Sec. VI-B: RPRF passes between the obstacles",
            "final position [" + Fmt(rprf->final_position[0], 3) + ", " +
                Fmt(rprf->final_position[1], 3) + "], " + Fmt(along, 3) + " m past the gap centre",
            along > 1.0);
    } else {
      claim("Sec. VI-C: no collision with RP", "min distance " + Fmt(rp->min_distance) + " >= 0.2",
            !rp->collision);
      claim("Sec. VI-C: no collision with RPRF", "min distance " + Fmt(rprf->min_distance) + " >= 0.2",
            !rprf->collision);
      const double a = rp->agent_max_vstar_rate[0], b = rprf->agent_max_vstar_rate[0];
      claim("Sec. VI-C: RP's v*_1 changes suddenly, RPRF's does not",
            "agent 1 max dv*/dt: RP " + Fmt(a) + " at t = " + Fmt(rp->vstar_rate_peak_time[0]) +
                " s vs RPRF " + Fmt(b) + " m/s^2 (x" + Fmt(a / b, 3) + ")",
            a > 2.0 * b);
    }
  }

  // A small sweep of Sec. VI-B start positions (5 x 5), RP vs RPRF.
  {
    SweepOptions so;
    so.sweep = opt.scenarios + "/sweeps/sec6b_start_small.yaml";
    so.output = opt.out + "/sec6b_start_small.h5";
    so.quiet = true;
    std::remove(so.output.c_str());
    std::remove((so.output + ".journal").c_str());
    const int code = RunSweep(so);
    std::string journal, error;
    bool complete = false;
    SweepHeader h;
    std::vector<RunRecord> recs;
    std::size_t good = 0;
    if (code != kExitOk || !ReadResultsJournal(so.output, &journal, &complete, &error) ||
        !ParseJournal(journal, &h, &recs, &good, &error)) {
      claim("Sec. VI-B start-position sweep ran", "exit code " + std::to_string(code), false);
    } else {
      md << "## Sec. VI-B from 25 start positions (x in [-3, -1], y in [1, 3])\n\n"
         << "| filter | runs | collisions | smallest min distance (m) |\n|---|---|---|---|\n";
      std::vector<long> coll(h.filters.size(), 0), runs(h.filters.size(), 0);
      std::vector<double> worst(h.filters.size(), 1e300);
      for (const RunRecord& r : recs) {
        ++runs[r.filter];
        for (const auto& x : r.numbers) {
          if (x.first == "collision" && x.second > 0.5) ++coll[r.filter];
          if (x.first == "min_distance") worst[r.filter] = std::min(worst[r.filter], x.second);
        }
      }
      for (std::size_t f = 0; f < h.filters.size(); ++f) {
        md << "| " << h.filters[f] << " | " << runs[f] << " | " << coll[f] << " | " << Fmt(worst[f])
           << " |\n";
        if (h.filters[f] == "rprf") {
          claim("Sec. VI-B sweep: RPRF never collides from 25 start positions",
                std::to_string(coll[f]) + " of " + std::to_string(runs[f]) + " collide", coll[f] == 0);
        }
        if (h.filters[f] == "rp") {
          claim("Sec. VI-B sweep: RP collides from many start positions",
                std::to_string(coll[f]) + " of " + std::to_string(runs[f]) + " collide", coll[f] > 0);
        }
      }
      md << "\n";
    }
  }

  md << "## Claims\n\n| claim | evidence | holds |\n|---|---|---|\n";
  for (const std::string& c : claims) md << c << "\n";
  md << "\n";

  if (opt.plots) {
    const std::string py = "/usr/bin/python3";
    auto run = [&](const std::string& script, const std::string& file) {
      const std::string cmd = py + " '" + opt.tools + "/" + script + "' '" + opt.out + "/" + file +
                              "' > /dev/null";
      if (std::system(cmd.c_str()) != 0) {
        std::cerr << "reproduce: plotting failed: " << cmd << "\n";
        ok = false;
      }
    };
    run("plot_map.py", "example2.h5");
    run("plot_map.py", "example3.h5");
    run("plot_trace.py", "sec6b.h5");
    run("plot_trace.py", "sec6c.h5");
    run("plot_sweep.py", "sec6b_start_small.h5");
    md << "Figures: example2_rp.png (Example 2), example3_rprf.png and example3_feasible_sets.png "
          "(Example 3), sec6b_trajectories.png, sec6b_vstar.png, sec6b_min_distance.png "
          "(Sec. VI-B), sec6c_trajectories.png, sec6c_vstar.png, sec6c_min_distance.png (Sec. VI-C), "
          "sec6b_start_small_heatmap.png (start-position sweep).\n";
  }
  WriteFile(opt.out + "/summary.md", md.str());
  std::cout << md.str();
  return ok ? kExitOk : kExitRunFailed;
}

}  // namespace

void AddReproduceCommand(CLI::App& app, int* exit_code) {
  auto opt = std::make_shared<ReproduceOptions>();
  CLI::App* cmd = app.add_subcommand(
      "reproduce", "Reproduce the paper's Examples 1-3 and Sec. VI-B/VI-C into a folder");
  cmd->add_option("-o,--output", opt->out, "Output folder (created if missing)")->required();
  cmd->add_option("--scenarios", opt->scenarios, "Scenario folder (holds paper/)")->capture_default_str();
  cmd->add_option("--tools", opt->tools, "Folder of the plotting scripts")->capture_default_str();
  cmd->add_flag("!--no-plots", opt->plots, "Skip the PNG figures");
  cmd->callback([opt, exit_code]() { *exit_code = RunReproduce(*opt); });
}

}  // namespace safeqp::app
