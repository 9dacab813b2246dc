// safeqp compare A.h5 B.h5 [--abs 1e-9] [--rel 1e-6] [--tol METRIC=ABS,REL]...
//                          [--json] [--all]
//
// Result regressions: compares two traces, two maps or two sweep tables of
// one scenario (io/result_compare.h says which metrics and how), e.g. last
// release's results and this build's. A pair of numbers agrees when
// |a - b| <= abs + rel max(|a|, |b|); defaults abs = 1e-9 (in the metric's
// unit) and rel = 1e-6, i.e. agreement to about six significant digits,
// tight enough to catch any change of the algorithm and loose enough for a
// change of the compiler's floating-point contraction. --tol overrides them
// per metric, by name ("min_distance", "p") or by group and name
// ("rprf/min_distance"); repeatable.
//
// Prints a table of the metrics beyond tolerance (--all: every metric) with
// the largest absolute and relative difference and the worst pair; --json
// prints the same as one JSON object. Exit 0 when everything agrees, 1 when a
// metric differs beyond its tolerance, 2 on bad input (not a safeqp file,
// files of two kinds or two scenarios, a metric in one file only).
#include <cstdio>
#include <iostream>
#include <memory>

#include "commands.h"
#include "common.h"
#include "safeqp/io/result_compare.h"

namespace safeqp::app {

namespace {

struct CompareCommandOptions {
  std::string a, b;
  double abs = Tolerance().abs, rel = Tolerance().rel;
  std::vector<std::string> tol;
  bool json = false, all = false;
};

std::string Where(const MetricComparison& m, const std::string& kind) {
  std::string w = m.where == "/" ? "" : m.where.substr(1) + "/";
  w += m.metric;
  if (m.worst >= 0 && m.elements > 1) {
    w += (kind == "sweep" && m.where == "/results" ? " (row " : " [") + std::to_string(m.worst) +
         (kind == "sweep" && m.where == "/results" ? ")" : "]");
  }
  return w;
}

int RunCompare(const CompareCommandOptions& opt) {
  CompareOptions options;
  options.tolerance = Tolerance{opt.abs, opt.rel};
  if (!(opt.abs >= 0) || !(opt.rel >= 0)) {
    std::cerr << "safeqp compare: --abs and --rel must be >= 0\n";
    return kExitBadInput;
  }
  std::string error;
  for (const std::string& t : opt.tol) {
    if (!ParseToleranceOption(t, &options, &error)) {
      std::cerr << "safeqp compare: " << error << "\n";
      return kExitBadInput;
    }
  }
  CompareReport report;
  if (!CompareResultFiles(opt.a, opt.b, options, &report, &error)) {
    std::cerr << "safeqp compare: " << error << "\n";
    return kExitBadInput;
  }
  long differing = 0;
  for (const MetricComparison& m : report.metrics) differing += m.differs();
  if (opt.json) {
    Json j;
    j["kind"] = report.kind;
    j["scenario"] = report.scenario;
    j["a"] = opt.a;
    j["b"] = opt.b;
    j["differs"] = report.differs();
    j["metrics_compared"] = report.metrics.size();
    j["metrics_differing"] = differing;
    j["notes"] = report.notes;
    Json& metrics = j["metrics"] = Json::array();
    for (const MetricComparison& m : report.metrics) {
      if (!opt.all && !m.differs()) continue;
      Json& mj = metrics.emplace_back();
      mj["where"] = m.where;
      mj["metric"] = m.metric;
      mj["elements"] = m.elements;
      mj["beyond"] = m.beyond;
      mj["max_abs"] = m.max_abs;
      mj["max_rel"] = m.max_rel;
      mj["a"] = m.a;
      mj["b"] = m.b;
      mj["worst"] = m.worst;
      mj["abs_tol"] = m.tolerance.abs;
      mj["rel_tol"] = m.tolerance.rel;
      mj["note"] = m.note;
      mj["differs"] = m.differs();
    }
    std::cout << DumpJson(j) << "\n";
  } else {
    std::printf("%s %s: %s vs %s\n", report.kind.c_str(), report.scenario.c_str(), opt.a.c_str(),
                opt.b.c_str());
    for (const std::string& n : report.notes) std::printf("note: %s\n", n.c_str());
    if (differing > 0 || opt.all) {
      std::printf("%-34s %9s %11s %11s %13s %13s  %s\n", "metric [worst element]", "beyond",
                  "max |a-b|", "max rel", "a", "b", "tolerance abs, rel");
      for (const MetricComparison& m : report.metrics) {
        if (!opt.all && !m.differs()) continue;
        char beyond[32];
        std::snprintf(beyond, sizeof beyond, "%ld/%ld", m.beyond, m.elements);
        if (!m.note.empty()) {
          std::printf("%-34s %9s  %s\n", Where(m, report.kind).c_str(), beyond, m.note.c_str());
        } else {
          std::printf("%-34s %9s %11.3g %11.3g %13.6g %13.6g  %g, %g\n",
                      Where(m, report.kind).c_str(), beyond, m.max_abs, m.max_rel, m.a, m.b,
                      m.tolerance.abs, m.tolerance.rel);
        }
      }
    }
    std::printf("%zu metrics compared, %ld beyond tolerance\n", report.metrics.size(), differing);
  }
  return report.differs() ? kExitRunFailed : kExitOk;
}

}  // namespace

void AddCompareCommand(CLI::App& app, int* exit_code) {
  auto opt = std::make_shared<CompareCommandOptions>();
  CLI::App* cmd = app.add_subcommand(
      "compare", "Compare two traces, maps or sweep tables of one scenario, metric by metric");
  cmd->add_option("a", opt->a, "First file (e.g. the reference)")->required();
  cmd->add_option("b", opt->b, "Second file")->required();
  cmd->add_option("--abs", opt->abs, "Default absolute tolerance (default 1e-9)");
  cmd->add_option("--rel", opt->rel, "Default relative tolerance (default 1e-6)");
  cmd->add_option("--tol", opt->tol, "Tolerance of one metric: METRIC=ABS,REL (repeatable)");
  cmd->add_flag("--json", opt->json, "Print the comparison as JSON");
  cmd->add_flag("--all", opt->all, "List every metric, not only those beyond tolerance");
  cmd->callback([opt, exit_code]() { *exit_code = RunCompare(*opt); });
}

}  // namespace safeqp::app
