#include "safeqp/io/results_table.h"

#include <hdf5.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <sstream>

#include "safeqp/core/version.h"
#include "safeqp/io/h5_writer.h"
#include "safeqp/io/json.h"
#include "safeqp/io/units.h"
#include "safeqp/io/yaml_guard.h"

namespace safeqp {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

class RecordVisitor final : public MetricVisitor {
 public:
  explicit RecordVisitor(RunRecord* r) : r_(r) {}
  void Scalar(const char* name, double value) override { r_->numbers.emplace_back(name, value); }
  void Integer(const char* name, long value) override {
    r_->numbers.emplace_back(name, static_cast<double>(value));
  }
  void Boolean(const char* name, bool value) override {
    r_->numbers.emplace_back(name, value ? 1.0 : 0.0);
  }
  void Text(const char* name, const std::string& value) override {
    const std::string n = name;
    if (n == "status") {
      StringToEnum(RunStatusNames(), value, &r_->status);
    } else if (n == "message") {
      r_->message = value;
    } else {
      r_->texts.emplace_back(n, value);
    }
  }
  void PerAgent(const char* name, const std::vector<double>& value) override {
    r_->arrays.emplace_back(name, value);
  }

 private:
  RunRecord* r_;
};

}  // namespace

void FillMetrics(const RunSummary& s, RunRecord* r) {
  RecordVisitor v(r);
  VisitMetrics(s, &v);
}

std::string HeaderLine(const SweepHeader& h) {
  Json j;
  j["safeqp_sweep"] = 1;
  j["fingerprint"] = h.fingerprint;
  j["shard"] = std::to_string(h.shard_k) + "/" + std::to_string(h.shard_n);
  j["runs"] = h.runs_total;
  j["filters"] = h.filters;
  j["parameters"] = h.parameters;
  j["sweep_text"] = h.sweep_text;
  j["base_text"] = h.base_text;
  j["base_sets"] = h.base_sets;
  return DumpJson(j);
}

std::string RecordLine(const RunRecord& r) {
  Json j;
  j["run"] = r.run;
  j["point"] = r.point;
  j["filter"] = r.filter;
  j["seed"] = r.seed;
  j["params"] = r.params;
  j["status"] = ToString(r.status);
  j["message"] = r.message;
  Json& numbers = j["numbers"] = Json::object();
  for (const auto& [name, value] : r.numbers) numbers[name] = value;
  Json& texts = j["texts"] = Json::object();
  for (const auto& [name, value] : r.texts) texts[name] = value;
  Json& arrays = j["arrays"] = Json::object();
  for (const auto& [name, value] : r.arrays) arrays[name] = value;
  return DumpJson(j);
}

bool ParseJournal(const std::string& text, SweepHeader* h, std::vector<RunRecord>* records,
                  std::size_t* good_bytes, std::string* error) {
  records->clear();
  *good_bytes = 0;
  std::size_t pos = 0;
  bool have_header = false;
  while (pos < text.size()) {
    const std::size_t nl = text.find('\n', pos);
    if (nl == std::string::npos) break;  // A torn last line (no newline yet).
    // A line that is no JSON object, or lacks a field, ends the parse.
    const std::optional<Json> line = ParseJson(text.substr(pos, nl - pos));
    if (!line || !line->is_object()) break;
    const Json& n = *line;
    try {
      if (!have_header) {
        if (!n.contains("safeqp_sweep")) {
          *error = "not a safeqp sweep journal (no header line)";
          return false;
        }
        h->fingerprint = n.at("fingerprint").get<std::string>();
        const std::string shard = n.at("shard").get<std::string>();
        std::sscanf(shard.c_str(), "%d/%d", &h->shard_k, &h->shard_n);
        h->runs_total = n.at("runs").get<long>();
        h->filters = n.at("filters").get<std::vector<std::string>>();
        h->parameters = n.at("parameters").get<std::vector<std::string>>();
        h->sweep_text = n.at("sweep_text").get<std::string>();
        h->base_text = n.at("base_text").get<std::string>();
        if (n.contains("base_sets")) {
          h->base_sets = n.at("base_sets").get<std::vector<std::string>>();
        }
        have_header = true;
      } else {
        RunRecord r;
        r.run = n.at("run").get<long>();
        r.point = n.at("point").get<long>();
        r.filter = n.at("filter").get<int>();
        r.seed = n.at("seed").get<std::uint64_t>();
        r.params = n.at("params").get<std::vector<std::string>>();
        // A status this version does not know ends the parse like a damaged line.
        if (!StringToEnum(RunStatusNames(), n.at("status").get<std::string>(), &r.status)) break;
        r.message = n.at("message").get<std::string>();
        // Absent maps are empty (as the YAML-based reader of earlier versions took them).
        const Json none = Json::object();
        const Json& numbers = n.contains("numbers") ? n.at("numbers") : none;
        const Json& texts = n.contains("texts") ? n.at("texts") : none;
        const Json& arrays = n.contains("arrays") ? n.at("arrays") : none;
        for (const auto& [key, value] : numbers.items())
          r.numbers.emplace_back(key, JsonDouble(value));
        for (const auto& [key, value] : texts.items()) {
          r.texts.emplace_back(key, value.get<std::string>());
        }
        for (const auto& [key, values] : arrays.items()) {
          std::vector<double> v;
          for (const Json& x : values) v.push_back(JsonDouble(x));
          r.arrays.emplace_back(key, v);
        }
        records->push_back(std::move(r));
      }
    } catch (const std::exception&) {  // Json::exception, or JsonDouble's.
      break;
    }
    pos = nl + 1;
    *good_bytes = pos;
  }
  if (!have_header) {
    *error = "not a safeqp sweep journal (no header line)";
    return false;
  }
  return true;
}

namespace {

// Column layout of a set of records: names in first-seen order.
struct Columns {
  std::vector<std::string> numbers, texts, arrays;
  std::map<std::string, std::size_t> array_width;
};

Columns Layout(const std::vector<RunRecord>& records) {
  Columns c;
  auto add = [](std::vector<std::string>* v, const std::string& n) {
    if (std::find(v->begin(), v->end(), n) == v->end()) v->push_back(n);
  };
  for (const RunRecord& r : records) {
    for (const auto& x : r.numbers) add(&c.numbers, x.first);
    for (const auto& x : r.texts) add(&c.texts, x.first);
    for (const auto& x : r.arrays) {
      add(&c.arrays, x.first);
      c.array_width[x.first] = std::max(c.array_width[x.first], x.second.size());
    }
  }
  return c;
}

template <typename T>
const T* Lookup(const std::vector<std::pair<std::string, T>>& v, const std::string& name) {
  for (const auto& x : v) {
    if (x.first == name) return &x.second;
  }
  return nullptr;
}

// Attributes units ("1" when dimensionless; boolean = 1 for a 0/1 flag) of
// metric column `name`.
void WriteUnit(H5Writer* f, const std::string& name) {
  bool boolean = false;
  const std::string unit = MetricUnit(name, &boolean);
  f->Units("/results/" + name, unit.empty() ? "1" : unit);
  if (boolean) f->Attr("/results/" + name, "boolean", std::int64_t{1});
}

bool IsNumber(const std::string& s, double* out) {
  char* end = nullptr;
  *out = std::strtod(s.c_str(), &end);
  return !s.empty() && end == s.c_str() + s.size();
}

// Typed columns: what a column's values are, as written (YAML) or as VisitMetrics reports.
enum class ValueKind { kBool, kInt, kFloat, kText };

bool IsBool(const std::string& s, std::uint8_t* out) {
  for (const char* t : {"true", "True", "TRUE"}) {
    if (s == t) return *out = 1, true;
  }
  for (const char* f : {"false", "False", "FALSE"}) {
    if (s == f) return *out = 0, true;
  }
  return false;
}

bool IsInteger(const std::string& s, std::int64_t* out) {
  const std::size_t digits = s.find_first_not_of("+-") == 1 ? 1 : 0;
  if (s.size() <= digits || s.find_first_not_of("0123456789", digits) != std::string::npos) {
    return false;
  }
  errno = 0;
  *out = std::strtoll(s.c_str(), nullptr, 10);
  return errno != ERANGE;
}

// The kind of a parameter column: bool when every value is a YAML boolean, int
// when every value is an integer, float when every value is a number, else text.
ValueKind KindOf(const std::vector<std::string>& values) {
  bool b = !values.empty(), i = b, f = b;
  for (const std::string& v : values) {
    std::uint8_t bv = 0;
    std::int64_t iv = 0;
    double fv = 0;
    b = b && IsBool(v, &bv);
    i = i && IsInteger(v, &iv);
    f = f && IsNumber(v, &fv);
  }
  return b ? ValueKind::kBool : i ? ValueKind::kInt : f ? ValueKind::kFloat : ValueKind::kText;
}

// The kind of every scalar metric, from VisitMetrics itself.
class KindVisitor final : public MetricVisitor {
 public:
  std::map<std::string, ValueKind> kinds;
  void Scalar(const char* name, double) override { kinds[name] = ValueKind::kFloat; }
  void Integer(const char* name, long) override { kinds[name] = ValueKind::kInt; }
  void Boolean(const char* name, bool) override { kinds[name] = ValueKind::kBool; }
  void Text(const char*, const std::string&) override {}
  void PerAgent(const char*, const std::vector<double>&) override {}
};

// Agent names of a scenario text (its `name`, else "agent<k>"); empty when the
// text has no agent list.
std::vector<std::string> AgentNames(const std::string& scenario_text) {
  std::vector<std::string> names;
  const YAML::Node root = ParseYaml(scenario_text).root;
  if (!root.IsMap()) return names;
  const YAML::Node agents = root["agents"];
  if (!agents || !agents.IsSequence()) return names;  // No key: an invalid node, which throws.
  for (std::size_t k = 0; k < agents.size(); ++k) {
    const YAML::Node a = agents[k];
    const YAML::Node name = a.IsMap() ? a["name"] : YAML::Node();
    names.push_back(name && name.IsScalar() ? name.Scalar() : "agent" + std::to_string(k));
  }
  return names;
}

// Labels of the W columns of a per-agent metric: the agent names, or
// "name,c" for c < W / agents (final_position); "0".."W-1" when W is no
// multiple of the agent count.
std::vector<std::string> AgentColumns(const std::vector<std::string>& agents, std::size_t width) {
  std::vector<std::string> labels;
  const std::size_t a = agents.size();
  if (a == 0 || width % a != 0) {
    for (std::size_t k = 0; k < width; ++k) labels.push_back(std::to_string(k));
    return labels;
  }
  const std::size_t per = width / a;
  for (std::size_t k = 0; k < width; ++k) {
    labels.push_back(per == 1 ? agents[k] : agents[k / per] + "," + std::to_string(k % per));
  }
  return labels;
}

std::string FilterName(const SweepHeader& h, const RunRecord& r) {
  return r.filter >= 0 && r.filter < static_cast<int>(h.filters.size()) ? h.filters[r.filter] : "?";
}

}  // namespace

bool WriteResults(const std::string& path, const SweepHeader& h,
                  const std::vector<RunRecord>& records, bool complete, std::string* error) {
  H5Writer f(path);
  const std::uint64_t R = records.size();
  f.Attr("/", "safeqp_version", std::string(kVersion));
  f.Group("/results");
  std::vector<std::int32_t> run(R), point(R);
  std::vector<std::uint64_t> seed(R);
  std::vector<std::string> filter(R), status(R), message(R);
  for (std::size_t i = 0; i < R; ++i) {
    run[i] = static_cast<std::int32_t>(records[i].run);
    point[i] = static_cast<std::int32_t>(records[i].point);
    filter[i] = FilterName(h, records[i]);
    seed[i] = records[i].seed;
    status[i] = ToString(records[i].status);
    message[i] = records[i].message;
  }
  f.Write("/results/run", {R}, run.data());
  f.Write("/results/point", {R}, point.data());
  f.Write("/results/filter", filter);
  f.Write("/results/seed", {R}, seed.data());
  f.Write("/results/status", status);
  f.Write("/results/message", message);
  for (const char* n : {"run", "point", "seed"}) f.Units(std::string("/results/") + n, "1");
  f.Units("/results/filter", "");
  f.Units("/results/status", "");
  f.Units("/results/message", "");
  f.Group("/results/param");
  for (std::size_t k = 0; k < h.parameters.size(); ++k) {
    std::vector<std::string> text(R);
    for (std::size_t i = 0; i < R; ++i) {
      text[i] = k < records[i].params.size() ? records[i].params[k] : "";
    }
    const std::string name = "/results/param/" + std::to_string(k);
    const ValueKind kind = KindOf(text);
    const bool numeric = kind != ValueKind::kText;
    if (kind == ValueKind::kBool) {
      std::vector<std::uint8_t> v(R);
      for (std::size_t i = 0; i < R; ++i) IsBool(text[i], &v[i]);
      f.WriteBool(name, {R}, v.data());
    } else if (kind == ValueKind::kInt) {
      std::vector<std::int64_t> v(R);
      for (std::size_t i = 0; i < R; ++i) IsInteger(text[i], &v[i]);
      f.Write(name, {R}, v.data());
    } else if (kind == ValueKind::kFloat) {
      std::vector<double> v(R);
      for (std::size_t i = 0; i < R; ++i) IsNumber(text[i], &v[i]);
      f.Write(name, {R}, v.data());
    } else {
      f.Write(name, text);
    }
    f.Attr(name, "path", h.parameters[k]);
    const std::string unit = FieldUnit(h.parameters[k]);
    // Text holding numbers (a vector "[-2, 2]") keeps the field's unit.
    f.Units(name, numeric && unit.empty() ? "1" : unit);
  }
  const Columns c = Layout(records);
  KindVisitor kinds;
  VisitMetrics(RunSummary(), &kinds);
  for (const std::string& n : c.numbers) {
    std::vector<double> col(R, kNaN);
    bool whole = true;  // Every run has a finite value: the column can keep its type.
    for (std::size_t i = 0; i < R; ++i) {
      if (const double* v = Lookup(records[i].numbers, n)) col[i] = *v;
      whole = whole && std::isfinite(col[i]);
    }
    const auto kind = kinds.kinds.find(n);
    const ValueKind k = kind == kinds.kinds.end() || !whole ? ValueKind::kFloat : kind->second;
    if (k == ValueKind::kBool) {
      std::vector<std::uint8_t> v(R);
      for (std::size_t i = 0; i < R; ++i) v[i] = col[i] != 0 ? 1 : 0;
      f.WriteBool("/results/" + n, {R}, v.data());
    } else if (k == ValueKind::kInt) {
      std::vector<std::int64_t> v(R);
      for (std::size_t i = 0; i < R; ++i) v[i] = std::llround(col[i]);
      f.Write("/results/" + n, {R}, v.data());
    } else {
      f.Write("/results/" + n, {R}, col.data());
    }
    WriteUnit(&f, n);
  }
  for (const std::string& n : c.texts) {
    std::vector<std::string> col(R);
    for (std::size_t i = 0; i < R; ++i) {
      if (const std::string* v = Lookup(records[i].texts, n)) col[i] = *v;
    }
    f.Write("/results/" + n, col);
    f.Units("/results/" + n, "");
  }
  const std::vector<std::string> agents = AgentNames(h.base_text);
  for (const std::string& n : c.arrays) {
    const std::size_t W = c.array_width.at(n);
    std::vector<double> col(R * W, kNaN);
    for (std::size_t i = 0; i < R; ++i) {
      if (const std::vector<double>* v = Lookup(records[i].arrays, n)) {
        std::copy(v->begin(), v->end(), col.begin() + i * W);
      }
    }
    f.Write("/results/" + n, {R, static_cast<std::uint64_t>(W)}, col.data());
    WriteUnit(&f, n);
    f.Attr("/results/" + n, "columns", AgentColumns(agents, W));
    f.Attr("/results/" + n, "agent_names", agents);
  }
  f.Attr("/results", "parameter_paths", h.parameters);
  f.Attr("/results", "filter_names", h.filters);
  f.Attr("/results", "fingerprint", h.fingerprint);
  f.Attr("/results", "shard", std::to_string(h.shard_k) + "/" + std::to_string(h.shard_n));
  f.Attr("/results", "runs_total", static_cast<std::int64_t>(h.runs_total));
  f.Attr("/results", "complete", static_cast<std::int64_t>(complete ? 1 : 0));
  std::string journal = HeaderLine(h) + "\n";
  for (const RunRecord& r : records) journal += RecordLine(r) + "\n";
  f.Attr("/results", "sweep", h.sweep_text);
  f.Attr("/results", "base_scenario", h.base_text);
  f.Attr("/results", "base_sets", h.base_sets);
  f.WriteText("/journal", journal);
  f.Units("/journal", "");
  if (!f.Commit()) {
    *error = f.error();
    return false;
  }
  return true;
}

bool ReadResultsJournal(const std::string& path, std::string* journal, bool* complete,
                        std::string* error) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (file < 0) {
    *error = path + ": not an HDF5 file safeqp can read";
    return false;
  }
  bool ok = false;
  const hid_t set = H5Dopen2(file, "/journal", H5P_DEFAULT);
  const hid_t type = set >= 0 ? H5Dget_type(set) : -1;
  if (type >= 0 && H5Tget_class(type) == H5T_STRING && H5Tis_variable_str(type) > 0) {
    // One variable-length UTF-8 string.
    const hid_t mem = H5Tcopy(H5T_C_S1);
    char* chars = nullptr;
    ok = mem >= 0 && H5Tset_size(mem, H5T_VARIABLE) >= 0 && H5Tset_cset(mem, H5T_CSET_UTF8) >= 0 &&
         H5Dread(set, mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, &chars) >= 0 && chars != nullptr;
    if (ok) journal->assign(chars);
    if (chars != nullptr) H5free_memory(chars);
    if (mem >= 0) H5Tclose(mem);
  } else if (type >= 0 && H5Tget_class(type) == H5T_INTEGER) {
    // Older results files store the journal as uint8 bytes.
    const hid_t space = H5Dget_space(set);
    const hssize_t n = H5Sget_simple_extent_npoints(space);
    journal->assign(static_cast<std::size_t>(std::max<hssize_t>(n, 0)), '\0');
    ok = n >= 0 &&
         H5Dread(set, H5T_NATIVE_UINT8, H5S_ALL, H5S_ALL, H5P_DEFAULT, journal->data()) >= 0;
    H5Sclose(space);
  }
  if (type >= 0) H5Tclose(type);
  if (set >= 0) H5Dclose(set);
  *complete = false;
  const hid_t attr = H5Aopen_by_name(file, "/results", "complete", H5P_DEFAULT, H5P_DEFAULT);
  if (attr >= 0) {
    std::int64_t v = 0;
    if (H5Aread(attr, H5T_NATIVE_INT64, &v) >= 0) *complete = v == 1;
    H5Aclose(attr);
  }
  H5Fclose(file);
  if (!ok) *error = path + ": not a safeqp sweep results file (no /journal)";
  return ok;
}

bool WriteCsv(const std::string& path, const SweepHeader& h, const std::vector<RunRecord>& records,
              std::string* error) {
  const std::string tmp = path + ".tmp";
  std::ofstream out(tmp);
  if (!out) {
    *error = path + ": cannot write";
    return false;
  }
  const Columns c = Layout(records);
  auto quote = [](const std::string& s) {
    std::string q = "\"";
    for (char ch : s) q += ch == '"' ? std::string("\"\"") : std::string(1, ch);
    return q + "\"";
  };
  out << "run,point,filter,seed";
  for (const std::string& p : h.parameters) out << "," << quote(p);
  out << ",status,message";
  for (const std::string& n : c.numbers) out << "," << n;
  for (const std::string& n : c.texts) out << "," << n;
  for (const std::string& n : c.arrays) {
    for (std::size_t k = 0; k < c.array_width.at(n); ++k) out << "," << n << "[" << k << "]";
  }
  out << "\n";
  for (const RunRecord& r : records) {
    out << r.run << "," << r.point << "," << FilterName(h, r) << "," << r.seed;
    for (std::size_t k = 0; k < h.parameters.size(); ++k) {
      out << "," << quote(k < r.params.size() ? r.params[k] : "");
    }
    out << "," << ToString(r.status) << "," << quote(r.message);
    for (const std::string& n : c.numbers) {
      const double* v = Lookup(r.numbers, n);
      out << "," << (v ? NumberText(*v) : "");
    }
    for (const std::string& n : c.texts) {
      const std::string* v = Lookup(r.texts, n);
      out << "," << quote(v ? *v : "");
    }
    for (const std::string& n : c.arrays) {
      const std::vector<double>* v = Lookup(r.arrays, n);
      for (std::size_t k = 0; k < c.array_width.at(n); ++k) {
        out << "," << (v && k < v->size() ? NumberText((*v)[k]) : "");
      }
    }
    out << "\n";
  }
  out.close();
  if (!out || std::rename(tmp.c_str(), path.c_str()) != 0) {
    *error = path + ": cannot write (" + std::strerror(errno) + ")";
    std::remove(tmp.c_str());  // The previous CSV, if any, stays.
    return false;
  }
  return true;
}

}  // namespace safeqp
