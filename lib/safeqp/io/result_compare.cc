#include "safeqp/io/result_compare.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <set>
#include <sstream>

#include "safeqp/io/h5_reader.h"
#include "safeqp/io/results_table.h"

namespace safeqp {

namespace {

/// Attributes that identify a file rather than its results (checked or noted, not compared).
const std::set<std::string> kIdentityAttrs = {"safeqp_version", "scenario_name", "scenario",
                                              "source", "fingerprint"};

std::string Join(const std::vector<std::string>& v) {
  std::string s;
  for (const std::string& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

std::string Shape(const std::vector<std::uint64_t>& d) {
  std::string s = "(";
  for (std::size_t i = 0; i < d.size(); ++i) s += (i ? ", " : "") + std::to_string(d[i]);
  return s + ")";
}

std::string Child(const std::string& group, const std::string& name) {
  return group == "/" ? "/" + name : group + "/" + name;
}

/// The first line where two texts differ, as a note.
std::string TextDiff(const std::string& a, const std::string& b) {
  std::istringstream ia(a), ib(b);
  std::string la, lb;
  for (int line = 1;; ++line) {
    const bool ga = static_cast<bool>(std::getline(ia, la));
    const bool gb = static_cast<bool>(std::getline(ib, lb));
    if (!ga && !gb) return "";
    // Past the end of one text, show the other's next non-blank line.
    if (!ga) {
      la = "(end of text)";
      while (lb.find_first_not_of(" \t") == std::string::npos && std::getline(ib, lb)) ++line;
    }
    if (!gb) {
      lb = "(end of text)";
      while (la.find_first_not_of(" \t") == std::string::npos && std::getline(ia, la)) ++line;
    }
    if (la != lb || !ga || !gb) {
      return "first at line " + std::to_string(line) + ": \"" + la + "\" vs \"" + lb + "\"";
    }
  }
}

class Comparer {
 public:
  Comparer(const H5Reader& a, const H5Reader& b, const std::string& name_a,
           const std::string& name_b, const CompareOptions& o, CompareReport* r)
      : a_(a), b_(b), name_a_(name_a), name_b_(name_b), options_(o), report_(r) {}

  const std::string& error() const { return error_; }

  Tolerance ToleranceOf(const std::string& where, const std::string& metric) const {
    const std::string local = where == "/" ? metric : where.substr(1) + "/" + metric;
    auto it = options_.metric.find(local);
    if (it == options_.metric.end()) it = options_.metric.find(metric);
    return it == options_.metric.end() ? options_.tolerance : it->second;
  }

  /// Compares numbers element-wise.
  void Numbers(const std::string& where, const std::string& metric, const std::vector<double>& x,
               const std::vector<double>& y, const std::vector<std::uint64_t>& dx,
               const std::vector<std::uint64_t>& dy) {
    MetricComparison m;
    m.where = where;
    m.metric = metric;
    m.tolerance = ToleranceOf(where, metric);
    if (dx != dy || x.size() != y.size()) {
      m.elements = static_cast<long>(std::max(x.size(), y.size()));
      m.beyond = m.elements;
      m.note = "shape " + Shape(dx) + " vs " + Shape(dy);
      report_->metrics.push_back(m);
      return;
    }
    double worst_excess = -1;
    for (std::size_t i = 0; i < x.size(); ++i) {
      const double p = x[i], q = y[i];
      ++m.elements;
      double excess = 0;
      bool out = false;
      if (std::isnan(p) || std::isnan(q)) {
        out = std::isnan(p) != std::isnan(q);
        excess = out ? HUGE_VAL : 0;
      } else if (std::isinf(p) || std::isinf(q)) {
        out = p != q;
        excess = out ? HUGE_VAL : 0;
      } else {
        const double d = std::fabs(p - q), scale = std::max(std::fabs(p), std::fabs(q));
        m.max_abs = std::max(m.max_abs, d);
        if (scale > 0) m.max_rel = std::max(m.max_rel, d / scale);
        excess = d - (m.tolerance.abs + m.tolerance.rel * scale);
        out = excess > 0;
      }
      m.beyond += out;
      if (excess > worst_excess || i == 0) {
        worst_excess = excess;
        m.a = p;
        m.b = q;
        m.worst = static_cast<long>(i);
      }
    }
    if (m.elements == 0) m.worst = -1;
    report_->metrics.push_back(m);
  }

  void Texts(const std::string& where, const std::string& metric, const std::vector<std::string>& x,
             const std::vector<std::string>& y) {
    MetricComparison m;
    m.where = where;
    m.metric = metric;
    m.tolerance = Tolerance{0, 0};
    m.elements = static_cast<long>(std::max(x.size(), y.size()));
    for (std::size_t i = 0; i < std::max(x.size(), y.size()); ++i) {
      const std::string p = i < x.size() ? x[i] : "(none)", q = i < y.size() ? y[i] : "(none)";
      if (p != q) {
        if (m.beyond == 0) {
          m.note = "\"" + p.substr(0, 60) + "\" vs \"" + q.substr(0, 60) + "\"";
          m.worst = static_cast<long>(i);
        }
        ++m.beyond;
      }
    }
    report_->metrics.push_back(m);
  }

  bool Missing(const std::string& what, const std::string& path, bool in_a) {
    error_ = (in_a ? name_b_ : name_a_) + ": no " + what + " " + path + " (present in " +
             (in_a ? name_a_ : name_b_) + "): the files do not hold the same metrics";
    return false;
  }

  /// Compares the attributes of object `path`.
  bool Attributes(const std::string& path) {
    const std::vector<std::string> na = a_.AttrNames(path), nb = b_.AttrNames(path);
    for (const std::string& n : na) {
      if (std::find(nb.begin(), nb.end(), n) == nb.end())
        return Missing("attribute", path + "@" + n, true);
    }
    for (const std::string& n : nb) {
      if (std::find(na.begin(), na.end(), n) == na.end())
        return Missing("attribute", path + "@" + n, false);
    }
    for (const std::string& n : na) {
      if (kIdentityAttrs.count(n) != 0) continue;
      if (a_.AttrIsString(path, n) || b_.AttrIsString(path, n)) {
        std::vector<std::string> x, y;
        a_.ReadAttr(path, n, &x);
        b_.ReadAttr(path, n, &y);
        Texts(path, n, x, y);
      } else {
        std::vector<double> x, y;
        a_.ReadAttr(path, n, &x);
        b_.ReadAttr(path, n, &y);
        Numbers(path, n, x, y, {x.size()}, {y.size()});
      }
    }
    return true;
  }

  /// Compares group `path` and everything in it, but the members in `skip`.
  bool Group(const std::string& path, const std::set<std::string>& skip = {}) {
    if (!Attributes(path)) return false;
    const std::vector<std::string> ma = a_.Members(path), mb = b_.Members(path);
    for (const std::string& n : ma) {
      if (skip.count(n) == 0 && std::find(mb.begin(), mb.end(), n) == mb.end()) {
        return Missing(a_.IsGroup(Child(path, n)) ? "group" : "dataset", Child(path, n), true);
      }
    }
    for (const std::string& n : mb) {
      if (skip.count(n) == 0 && std::find(ma.begin(), ma.end(), n) == ma.end()) {
        return Missing(b_.IsGroup(Child(path, n)) ? "group" : "dataset", Child(path, n), false);
      }
    }
    for (const std::string& n : ma) {
      if (skip.count(n) != 0) continue;
      const std::string c = Child(path, n);
      if (a_.IsGroup(c) != b_.IsGroup(c)) {
        error_ = c + " is a group in one file and a dataset in the other";
        return false;
      }
      if (a_.IsGroup(c)) {
        if (!Group(c)) return false;
        continue;
      }
      if (a_.DatasetIsString(c) || b_.DatasetIsString(c)) {
        std::vector<std::string> x, y;
        a_.ReadDataset(c, &x);
        b_.ReadDataset(c, &y);
        Texts(path, n, x, y);
      } else {
        std::vector<double> x, y;
        std::vector<std::uint64_t> dx, dy;
        a_.ReadDataset(c, &x, &dx);
        b_.ReadDataset(c, &y, &dy);
        Numbers(path, n, x, y, dx, dy);
      }
      if (!Attributes(c)) return false;
    }
    return true;
  }

 private:
  const H5Reader& a_;
  const H5Reader& b_;
  std::string name_a_, name_b_;
  const CompareOptions& options_;
  CompareReport* report_;
  std::string error_;
};

std::string Kind(const H5Reader& f) {
  if (f.IsGroup("/results") && f.IsDataset("/journal")) return "sweep";
  std::vector<std::string> name;
  if (!f.ReadAttr("/", "scenario_name", &name)) return "";
  if (f.IsDataset("/neighbors")) return "map";
  std::vector<std::string> runs;
  if (f.ReadAttr("/", "runs", &runs)) return "trace";
  return "";
}

std::string Attr1(const H5Reader& f, const std::string& path, const std::string& name) {
  std::vector<std::string> v;
  return f.ReadAttr(path, name, &v) && !v.empty() ? v[0] : "";
}

/// The base scenario's name and the swept parameters of a sweep table.
bool SweepTableKey(const std::string& path, std::string* name, std::vector<std::string>* params,
                   std::string* base_text, std::string* error) {
  std::string journal;
  bool complete = false;
  if (!ReadResultsJournal(path, &journal, &complete, error)) return false;
  SweepHeader h;
  std::vector<RunRecord> records;
  std::size_t good = 0;
  if (!ParseJournal(journal, &h, &records, &good, error)) {
    *error = path + ": " + *error;
    return false;
  }
  *params = h.parameters;
  *base_text = h.base_text;
  try {
    const YAML::Node base = YAML::Load(h.base_text);
    *name = base["name"] ? base["name"].as<std::string>() : "";
  } catch (const std::exception&) {
    *name = "";
  }
  return true;
}

}  // namespace

bool CompareReport::differs() const {
  for (const MetricComparison& m : metrics) {
    if (m.differs()) return true;
  }
  return false;
}

bool CompareResultFiles(const std::string& a, const std::string& b, const CompareOptions& options,
                        CompareReport* report, std::string* error) {
  *report = CompareReport();
  const H5Reader fa(a), fb(b);
  for (const H5Reader* f : {&fa, &fb}) {
    if (!f->ok()) {
      *error = f->error() + " (compare reads safeqp traces, maps and sweep tables)";
      return false;
    }
  }
  const std::string ka = Kind(fa), kb = Kind(fb);
  for (const auto& [k, path] : {std::pair{ka, a}, std::pair{kb, b}}) {
    if (k.empty()) {
      *error = path +
               ": not a safeqp trace, map or sweep table (no scenario_name and runs, "
               "/neighbors, or /results and /journal)";
      return false;
    }
  }
  if (ka != kb) {
    *error = a + " is a " + ka + ", " + b + " a " + kb + ": compare needs two of one kind";
    return false;
  }
  report->kind = ka;
  const std::string va = Attr1(fa, "/", "safeqp_version"), vb = Attr1(fb, "/", "safeqp_version");
  if (va != vb) report->notes.push_back("written by safeqp " + va + " and " + vb);

  Comparer c(fa, fb, a, b, options, report);
  if (ka == "sweep") {
    std::string na, nb, ta, tb;
    std::vector<std::string> pa, pb;
    if (!SweepTableKey(a, &na, &pa, &ta, error) || !SweepTableKey(b, &nb, &pb, &tb, error)) {
      return false;
    }
    if (na != nb) {
      *error = "the sweeps are of different scenarios: " + a + " of \"" + na + "\", " + b +
               " of \"" + nb + "\"";
      return false;
    }
    if (pa != pb) {
      *error = "the sweeps vary different parameters: " + a + ": " + Join(pa) + "; " + b + ": " +
               Join(pb);
      return false;
    }
    std::vector<double> ra, rb;
    std::vector<std::uint64_t> da, db;
    fa.ReadDataset("/results/run", &ra, &da);
    fb.ReadDataset("/results/run", &rb, &db);
    if (ra != rb) {
      *error = "the tables hold different runs (" + std::to_string(ra.size()) + " and " +
               std::to_string(rb.size()) + " rows, or other run indices): compare complete " +
               "tables of one sweep, or merge their shards first";
      return false;
    }
    report->scenario = na;
    if (ta != tb) report->notes.push_back("the base scenario texts differ, " + TextDiff(ta, tb));
    if (Attr1(fa, "/results", "fingerprint") != Attr1(fb, "/results", "fingerprint")) {
      report->notes.push_back("the sweep fingerprints differ (other scenario text or options)");
    }
    if (!c.Group("/", {"journal"})) {
      *error = c.error();
      return false;
    }
    return true;
  }
  const std::string sa = Attr1(fa, "/", "scenario_name"), sb = Attr1(fb, "/", "scenario_name");
  if (sa != sb) {
    *error = "the files are of different scenarios: " + a + " of \"" + sa + "\", " + b + " of \"" +
             sb + "\"";
    return false;
  }
  report->scenario = sa;
  const std::string ta = Attr1(fa, "/", "scenario"), tb = Attr1(fb, "/", "scenario");
  if (ta != tb) report->notes.push_back("the scenario texts differ, " + TextDiff(ta, tb));
  if (!c.Group("/")) {
    *error = c.error();
    return false;
  }
  return true;
}

bool ParseToleranceOption(const std::string& text, CompareOptions* options, std::string* error) {
  const std::size_t eq = text.find('=');
  const std::size_t comma = text.find(',', eq == std::string::npos ? 0 : eq);
  const std::string what = "--tol " + text + ": expected METRIC=ABS,REL (e.g. min_distance=1e-6,0)";
  if (eq == std::string::npos || eq == 0 || comma == std::string::npos) {
    *error = what;
    return false;
  }
  const std::string sa = text.substr(eq + 1, comma - eq - 1), sr = text.substr(comma + 1);
  char* end = nullptr;
  const double abs = std::strtod(sa.c_str(), &end);
  const bool abs_ok = !sa.empty() && *end == '\0';
  const double rel = std::strtod(sr.c_str(), &end);
  const bool rel_ok = !sr.empty() && *end == '\0';
  if (!abs_ok || !rel_ok || !(abs >= 0) || !(rel >= 0) || !std::isfinite(abs) ||
      !std::isfinite(rel)) {
    *error = what + "; ABS and REL are numbers >= 0";
    return false;
  }
  options->metric[text.substr(0, eq)] = Tolerance{abs, rel};
  return true;
}

}  // namespace safeqp
