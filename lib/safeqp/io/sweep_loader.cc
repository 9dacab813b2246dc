#include "safeqp/io/sweep_loader.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>

#include "safeqp/io/yaml_guard.h"

namespace safeqp {

namespace {

/// Most errors reported for one sweep file (the rest are counted).
constexpr std::size_t kMaxSweepErrors = 100;
/// Most points of one sweep (10^5; each run keeps about 2 kB of record in
/// memory and in the journal): larger studies are split into several sweeps.
constexpr long kMaxSweepPoints = 100000;
/// Most runs (points x filters) of one sweep.
constexpr long kMaxSweepRuns = 400000;
constexpr double kRecordBytes = 2048;
/// Approximate CPU seconds of one run, the basis of the time estimate when a
/// sweep has too many points (before its base scenario is read): 13 ms, the
/// runs of the 5 x 5 Sec. VI-B sweep (sweep_sec6b_j1 in bench/baseline.json,
/// 12.8 ms of CPU per run); longer or larger scenarios take more.
constexpr double kApproxRunCpuSeconds = 0.013;
/// Approximate CPU seconds per agent-step of a small scenario, the basis of
/// the time estimate when a sweep has too many runs (its base scenario read):
/// 4.1 us, the Sec. VI-B simulation (sim_sec6b in bench/baseline.json).
constexpr double kApproxSmallAgentStepCpuSeconds = 4.1e-6;

class SweepReader {
 public:
  explicit SweepReader(std::string file) : file_(std::move(file)) {}

  void Error(const YAML::Node& n, const std::string& path, const std::string& message) {
    const YAML::Mark m = n.Mark();
    if (errors.size() >= kMaxSweepErrors) {
      ++more;  // Reported as one "... and N more errors" line.
      return;
    }
    errors.push_back({file_, m.line >= 0 ? m.line + 1 : 0, m.column >= 0 ? m.column + 1 : 0, path,
                      message, false});
  }

  bool Keys(const YAML::Node& n, const std::string& path, const std::vector<std::string>& allowed) {
    if (!n.IsMap()) {
      std::string list;
      for (const std::string& a : allowed) list += (list.empty() ? "" : ", ") + a;
      Error(n, path, "expected a mapping with keys " + list);
      return false;
    }
    bool ok = true;
    for (auto it = n.begin(); it != n.end(); ++it) {
      const std::string key = it->first.Scalar();
      bool known = false;
      for (const std::string& a : allowed) known = known || a == key;
      if (!known) {
        std::string list;
        for (const std::string& a : allowed) list += (list.empty() ? "" : ", ") + a;
        Error(it->first, path.empty() ? key : path + "." + key,
              "unknown key '" + key + "'; allowed keys: " + list);
        ok = false;
      }
    }
    return ok;
  }

  bool Number(const YAML::Node& n, const std::string& path, double* out) {
    if (n.IsScalar()) {
      const std::string& s = n.Scalar();
      char* end = nullptr;
      const double v = std::strtod(s.c_str(), &end);
      if (!s.empty() && end == s.c_str() + s.size()) {
        if (!std::isfinite(v)) {
          Error(n, path, "must be a finite number (got " + s + ")");
          return false;
        }
        *out = v;
        return true;
      }
    }
    Error(n, path, "expected a number");
    return false;
  }

  bool Integer(const YAML::Node& n, const std::string& path, long* out) {
    double v;
    if (!Number(n, path, &v)) return false;
    if (v != std::floor(v) || std::fabs(v) > 9.0e15) {
      Error(n, path, "must be an integer (got " + n.Scalar() + ")");
      return false;
    }
    *out = static_cast<long>(v);
    return true;
  }

  /// values | linspace | logspace of one path into `values`.
  bool AxisValues(const YAML::Node& n, const std::string& path, std::vector<std::string>* values) {
    const int given = (n["values"] ? 1 : 0) + (n["linspace"] ? 1 : 0) + (n["logspace"] ? 1 : 0);
    if (given != 1) {
      Error(n, path,
            "give exactly one of values, linspace: [min, max, n], logspace: [min, max, n]");
      return false;
    }
    if (const YAML::Node v = n["values"]) {
      if (!v.IsSequence() || v.size() == 0) {
        Error(v, path + ".values", "must be a non-empty sequence (an empty axis has no runs)");
        return false;
      }
      for (const YAML::Node& item : v) {
        YAML::Emitter e;
        e << YAML::Flow << item;
        values->push_back(e.c_str());
      }
      return true;
    }
    const bool log = !n["linspace"];
    const YAML::Node r = log ? n["logspace"] : n["linspace"];
    const std::string rp = path + (log ? ".logspace" : ".linspace");
    if (!r.IsSequence() || r.size() != 3) {
      Error(r, rp, "expected [min, max, number_of_points]");
      return false;
    }
    double a, b;
    long count;
    if (!Number(r[0], rp + "[0]", &a) || !Number(r[1], rp + "[1]", &b) ||
        !Integer(r[2], rp + "[2]", &count)) {
      return false;
    }
    if (count < 1 || count > kMaxSweepPoints) {
      Error(r[2], rp + "[2]",
            "number of points must be in [1, " + std::to_string(kMaxSweepPoints) +
                "] (an empty axis has no runs; a sweep has at most " +
                std::to_string(kMaxSweepPoints) + " points)");
      return false;
    }
    if (log && (a <= 0 || b <= 0)) {
      Error(r, rp, "logspace needs min > 0 and max > 0");
      return false;
    }
    for (long k = 0; k < count; ++k) {
      const double s = count == 1 ? 0.0 : static_cast<double>(k) / (count - 1);
      values->push_back(SweepValueText(log ? std::exp(std::log(a) + s * (std::log(b) - std::log(a)))
                                           : a + s * (b - a)));
    }
    return true;
  }

  bool Path(const YAML::Node& n, const std::string& where, std::string* out) {
    if (!n || !n.IsScalar() || n.Scalar().empty()) {
      Error(n ? n : YAML::Node(), where, "needs a field path, e.g. agents[0].position");
      return false;
    }
    *out = n.Scalar();
    return true;
  }

  std::vector<LoadMessage> errors;
  std::size_t more = 0;  ///< Errors beyond kMaxSweepErrors, not kept.
  /// Where each parameter path was given (for mapping base-scenario errors).
  std::map<std::string, YAML::Mark> path_marks;

 private:
  std::string file_;
};

bool ReadFile(const std::string& path, std::string* text) {
  std::string why;
  return ReadInputText(path, "scenario file", text, &why);
}

std::string Megabytes(double runs) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.0f MB", runs * kRecordBytes / 1e6);
  return buf;
}

// ", and about T" for `runs` runs of the base scenario at
// kApproxSmallAgentStepCpuSeconds per agent-step ("" without a valid duration).
std::string RunsTime(const Scenario& base, long runs) {
  const double steps = std::round(base.simulation.duration / base.simulation.dt_control);
  if (!std::isfinite(steps) || !(steps > 0.0)) return "";
  const double agent_steps = steps * static_cast<double>(base.agents.size());
  return ", and " +
         ApproxCpuTime(static_cast<double>(runs) * agent_steps * kApproxSmallAgentStepCpuSeconds) +
         " for " + ProblemNumber(agent_steps) +
         " agent-steps per run of the base at 4.1 us each, the Sec. VI-B rate in "
         "bench/baseline.json";
}

}  // namespace

SweepLoadResult LoadSweepFile(const std::string& path, const std::vector<std::string>& base_sets) {
  SweepLoadResult out;
  SweepSpec& spec = out.spec;
  spec.source_path = path;
  SweepReader rd(path);
  std::string why;
  if (!ReadInputText(path, "sweep file", &spec.text, &why)) {
    out.errors.push_back({path, 0, 0, "", why, false});
    return out;
  }
  const YamlParse parsed = ParseYaml(spec.text);
  if (!parsed.ok) {
    const YAML::Mark& m = parsed.error_mark;
    out.errors.push_back({path, m.line >= 0 ? m.line + 1 : 0, m.column >= 0 ? m.column + 1 : 0, "",
                          parsed.error, false});
    return out;
  }
  const YAML::Node root = parsed.root;
  if (!root || root.IsNull()) {
    out.errors.push_back({path, 0, 0, "",
                          "empty sweep file (no YAML content, only blank lines or comments)",
                          false});
    return out;
  }
  if (parsed.documents.size() > 1) {
    const YAML::Mark& m = parsed.documents[1];
    out.errors.push_back({path, m.line + 1, m.column + 1, "",
                          "a sweep file holds one YAML document; found a second one (after '---')",
                          false});
    return out;
  }
  try {
    if (!rd.Keys(root, "", {"base", "seed", "filters", "axes", "random", "description"})) {
      out.errors = rd.errors;
      if (rd.more > 0) {
        out.errors.push_back(
            {path, 0, 0, "", "... and " + std::to_string(rd.more) + " more errors", false});
      }
      return out;
    }
    if (!root["base"] || !root["base"].IsScalar()) {
      rd.Error(root, "base", "missing required key 'base' (the base scenario file)");
    } else {
      const std::string b = root["base"].Scalar();
      const std::size_t slash = path.rfind('/');
      const std::string dir = slash == std::string::npos ? "." : path.substr(0, slash);
      spec.base_path = b[0] == '/' ? b : dir + "/" + b;
      if (!ReadFile(spec.base_path, &spec.base_text)) {
        rd.Error(root["base"], "base", "cannot open base scenario " + spec.base_path);
      }
    }
    if (const YAML::Node s = root["seed"]) {
      long seed;
      if (rd.Integer(s, "seed", &seed)) {
        if (seed < 0) {
          rd.Error(s, "seed", "must be >= 0");
        } else {
          spec.seed = static_cast<std::uint64_t>(seed);
        }
      }
    }
    if (const YAML::Node f = root["filters"]) {
      if (!f.IsSequence() || f.size() == 0) {
        rd.Error(f, "filters", "expected a non-empty sequence of filter names");
      } else {
        for (const YAML::Node& n : f) spec.filters.push_back(n.Scalar());
      }
    }
    if (const YAML::Node axes = root["axes"]) {
      if (!axes.IsSequence()) rd.Error(axes, "axes", "expected a sequence of axes");
      for (std::size_t i = 0; axes.IsSequence() && i < axes.size(); ++i) {
        const YAML::Node a = axes[i];
        const std::string ap = "axes[" + std::to_string(i) + "]";
        SweepAxis axis;
        if (a.IsMap() && a["zip"]) {
          if (!rd.Keys(a, ap, {"zip"})) continue;
          const YAML::Node z = a["zip"];
          if (!z.IsSequence() || z.size() == 0) {
            rd.Error(z, ap + ".zip", "expected a non-empty sequence of {path, values | linspace}");
            continue;
          }
          bool ok = true;
          for (std::size_t k = 0; k < z.size(); ++k) {
            const std::string zp = ap + ".zip[" + std::to_string(k) + "]";
            std::string p;
            std::vector<std::string> values;
            if (!rd.Keys(z[k], zp, {"path", "values", "linspace", "logspace"}) ||
                !rd.Path(z[k]["path"], zp + ".path", &p) || !rd.AxisValues(z[k], zp, &values)) {
              ok = false;
              continue;
            }
            if (!axis.values.empty() && values.size() != axis.values[0].size()) {
              rd.Error(z[k], zp,
                       "zipped axes need equal lengths: this one has " +
                           std::to_string(values.size()) + " values, " + ap + ".zip[0] has " +
                           std::to_string(axis.values[0].size()));
              ok = false;
              continue;
            }
            rd.path_marks[p] = z[k]["path"].Mark();
            axis.paths.push_back(p);
            axis.values.push_back(values);
          }
          if (ok) spec.axes.push_back(axis);
          continue;
        }
        std::string p;
        std::vector<std::string> values;
        if (!rd.Keys(a, ap, {"path", "values", "linspace", "logspace"}) ||
            !rd.Path(a["path"], ap + ".path", &p) || !rd.AxisValues(a, ap, &values)) {
          continue;
        }
        rd.path_marks[p] = a["path"].Mark();
        axis.paths.push_back(p);
        axis.values.push_back(values);
        spec.axes.push_back(axis);
      }
    }
    if (const YAML::Node r = root["random"]) {
      if (rd.Keys(r, "random", {"count", "params"})) {
        if (!r["count"] || !rd.Integer(r["count"], "random.count", &spec.random_count) ||
            spec.random_count < 1) {
          rd.Error(r, "random.count", "needs count >= 1 (the number of samples)");
        }
        const YAML::Node ps = r["params"];
        if (!ps || !ps.IsSequence() || ps.size() == 0) {
          rd.Error(r, "random.params",
                   "needs a non-empty sequence of {path, uniform | normal | log_uniform}");
        }
        for (std::size_t k = 0; ps && ps.IsSequence() && k < ps.size(); ++k) {
          const std::string pp = "random.params[" + std::to_string(k) + "]";
          RandomParam rp;
          std::vector<std::string> keys = {"path"};
          for (const EnumName<RandomParam::Kind>& e : RandomKindNames()) keys.push_back(e.name);
          if (!rd.Keys(ps[k], pp, keys) || !rd.Path(ps[k]["path"], pp + ".path", &rp.path)) {
            continue;
          }
          int given = 0;
          for (const EnumName<RandomParam::Kind>& e : RandomKindNames()) {
            const std::string name = e.name;
            const YAML::Node d = ps[k][name];
            if (!d) continue;
            ++given;
            rp.kind = e.value;
            if (!d.IsSequence() || d.size() != 2 ||
                !rd.Number(d[0], pp + "." + name + "[0]", &rp.a) ||
                !rd.Number(d[1], pp + "." + name + "[1]", &rp.b)) {
              rd.Error(d, pp + "." + name, "expected two numbers");
              continue;
            }
            if (rp.kind == RandomParam::Kind::kNormal && rp.b < 0) {
              rd.Error(d, pp + "." + name, "needs [mean, std] with std >= 0");
            } else if (rp.kind != RandomParam::Kind::kNormal && !(rp.a < rp.b)) {
              rd.Error(d, pp + "." + name, "needs [low, high] with low < high");
            } else if (rp.kind == RandomParam::Kind::kLogUniform && rp.a <= 0) {
              rd.Error(d, pp + "." + name, "needs low > 0");
            }
          }
          if (given != 1) {
            rd.Error(ps[k], pp,
                     "give exactly one of uniform: [low, high], normal: [mean, std], "
                     "log_uniform: [low, high]");
            continue;
          }
          rd.path_marks[rp.path] = ps[k]["path"].Mark();
          spec.random.push_back(rp);
        }
      }
    }
  } catch (const YAML::Exception& e) {
    rd.Error(root, "", std::string("malformed sweep: ") + e.what());
  }
  out.errors = rd.errors;
  if (rd.more > 0) {
    out.errors.push_back(
        {path, 0, 0, "", "... and " + std::to_string(rd.more) + " more errors", false});
  }
  if (!out.errors.empty()) return out;
  const long points = spec.NumPoints();  // Saturates at LONG_MAX.
  if (points > kMaxSweepPoints) {
    std::string sizes;
    for (const SweepAxis& a : spec.axes)
      sizes += (sizes.empty() ? "" : " x ") + std::to_string(a.size());
    if (spec.random_count > 0) {
      sizes += (sizes.empty() ? "" : " x ") + std::to_string(spec.random_count) + " random";
    }
    out.errors.push_back(
        {path, 0, 0, "axes",
         "the sweep has " +
             (points == std::numeric_limits<long>::max() ? std::string("over 9.2e18")
                                                         : std::to_string(points)) +
             " points (" + sizes + "), more than the limit of " + std::to_string(kMaxSweepPoints) +
             " (its records alone would need about " + Megabytes(static_cast<double>(points)) +
             " of memory and journal per filter, and " +
             ApproxCpuTime(static_cast<double>(points) * kApproxRunCpuSeconds) +
             " per filter at 13 ms per run, the Sec. VI-B sweep's rate in "
             "bench/baseline.json); split it into several sweeps",
         false});
    return out;
  }
  // --set on the base: never on a path an axis sets (the axis would silently win).
  spec.base_sets = base_sets;
  const std::vector<std::string> axis_paths = spec.ParameterPaths();
  for (const std::string& set : base_sets) {
    const std::string p = set.substr(0, set.find('='));
    if (std::find(axis_paths.begin(), axis_paths.end(), p) != axis_paths.end()) {
      out.errors.push_back(
          {"--set " + set, 0, 0, p,
           "the sweep " + path + " has an axis on this path; drop --set " + p + " or the axis",
           false});
    }
  }
  if (!out.ok()) return out;
  // The first point against the base scenario: unknown paths and refused values.
  LoadResult base = LoadScenarioFile(spec.base_path, spec.ScenarioOverrides(0));
  for (const LoadMessage& e : base.errors) {
    LoadMessage m = e;
    for (const auto& pm : rd.path_marks) {
      if (e.file.rfind("--set " + pm.first + "=", 0) == 0) {
        m.file = path;
        m.line = pm.second.line + 1;
        m.column = pm.second.column + 1;
        m.message = "(in the base scenario " + spec.base_path + ") " + e.message;
      }
    }
    out.errors.push_back(m);
  }
  const long filters =
      static_cast<long>(spec.filters.empty() ? base.scenario.filters.size() : spec.filters.size());
  if (out.ok() && points * filters > kMaxSweepRuns) {
    out.errors.push_back(
        {path, 0, 0, "filters",
         "the sweep has " + std::to_string(points) + " points x " + std::to_string(filters) +
             " filters = " + std::to_string(points * filters) + " runs, more than the limit of " +
             std::to_string(kMaxSweepRuns) + " (about " +
             Megabytes(static_cast<double>(points * filters)) + " of records" +
             RunsTime(base.scenario, points * filters) + "); split it into several sweeps",
         false});
  }
  if (out.ok()) {
    for (const std::string& f : spec.filters) {
      bool found = false;
      for (const FilterParams& fp : base.scenario.filters) found = found || fp.name == f;
      if (!found) {
        std::string names;
        for (const FilterParams& fp : base.scenario.filters) names += " " + fp.name;
        out.errors.push_back({path, 0, 0, "filters",
                              "no filter '" + f + "' in the base scenario; choose from" + names,
                              false});
      }
    }
  }
  return out;
}

}  // namespace safeqp
